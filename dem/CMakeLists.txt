# dem: 2D bonded-particle DEM physics (no file parsing, no HDF5, never includes drillstring).
set(DEM_SOURCES
  src/cutting_control.cpp
  src/cutting_cutter.cpp
  src/cutting_domain.cpp
  src/cutting_fields.cpp
  src/cutting_run.cpp
  src/cutting_stats.cpp
  src/error.cpp
  src/forces.cpp
  src/generator.cpp
  src/laws.cpp
  src/lab_fits.cpp
  src/lab_tests.cpp
  src/outputs.cpp
  src/pressure.cpp
  src/random.cpp
  src/removal.cpp
  src/simulation.cpp
  src/specimen.cpp
  src/state.cpp
  src/step_estimate.cpp)
drillsim_add_library(dem ${DEM_SOURCES})
find_package(Threads REQUIRED)
# OpenMP parallelises the per-contact and per-particle loops; the reduction order is fixed, so
# results do not depend on the thread count. Without OpenMP the library runs serially.
find_package(OpenMP COMPONENTS CXX)
target_link_libraries(drillsim_dem PUBLIC Eigen3::Eigen Threads::Threads drillsim::params PRIVATE drillsim::options Boost::headers)
if(OpenMP_CXX_FOUND)
  target_link_libraries(drillsim_dem PRIVATE OpenMP::OpenMP_CXX)
  target_compile_definitions(drillsim_dem PRIVATE DRILLSIM_DEM_OPENMP=1)
endif()
# sqrt and friends need not set errno (nothing reads it): drops a branch per call in the kernels.
target_compile_options(drillsim_dem PRIVATE -fno-math-errno)
