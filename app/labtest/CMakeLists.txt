# labtest: single-cutter lab-test evaluation (filtering, noise statistics, area of cut,
# regression; GSL) and the record readers (CSV, HDF5). No dependency on the case/output layer,
# so that other tools can use it; its unit tests are tests/labtest/.
set(HDF5_PREFER_PARALLEL OFF)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(GSL 2.5 REQUIRED)
set(LABTEST_SOURCES
  src/analysis.cpp
  src/geometry.cpp
  src/record.cpp
  src/signal.cpp
  src/stats.cpp)
drillsim_add_library(labtest ${LABTEST_SOURCES})
target_include_directories(drillsim_labtest PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(drillsim_labtest PRIVATE ${HDF5_DEFINITIONS})
target_link_libraries(drillsim_labtest PUBLIC Eigen3::Eigen
                      PRIVATE GSL::gsl ${HDF5_C_LIBRARIES} drillsim::util drillsim::options)
