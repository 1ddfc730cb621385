# app: case files (toml++), outputs (HDF5 + summary.json), scenes and the drillsim CLI.
find_package(tomlplusplus 3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
# dem_calibrate's optimisers (BOBYQA, COBYLA): Debian libnlopt-cxx-dev.
find_package(NLopt REQUIRED CONFIG PATH_SUFFIXES nlopt_cxx NAMES NLopt)
if(NOT TARGET NLopt::nlopt_cxx)  # the C package's config was found first
  unset(NLopt_DIR CACHE)
  find_package(NLopt REQUIRED CONFIG PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx NO_DEFAULT_PATH)
endif()

add_subdirectory(labtest)

configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)

set(APP_SOURCES
  src/case.cpp
  src/cli.cpp
  src/output.cpp
  src/report.cpp
  src/run.cpp
  src/schema.cpp
  scenes/checkpoint_file.cpp
  scenes/cosim.cpp
  scenes/cosim_mpi.cpp
  scenes/coupling_files.cpp
  scenes/coupling_force_map.cpp
  scenes/coupling_law.cpp
  scenes/coupling_mpi.cpp
  scenes/coupling_resolution.cpp
  scenes/coupling_scenes.cpp
  scenes/cutter_test.cpp
  scenes/dem_calibrate.cpp
  scenes/dem_compression.cpp
  scenes/dem_cut.cpp
  scenes/dem_cut_series.cpp
  scenes/dem_snapshots.cpp
  scenes/dem_specimen.cpp
  scenes/dem_tables.cpp
  scenes/register.cpp
  scenes/string_scenes.cpp
  scenes/string_tables.cpp)
add_library(drillsim_app ${APP_SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_library(drillsim::app ALIAS drillsim_app)
# The app headers include neither HDF5 nor nlohmann_json: both are PRIVATE (HDF5 through the
# h5 layer; tests that read the outputs back link them themselves).
target_include_directories(drillsim_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(drillsim_app
  PUBLIC drillsim::drillstring drillsim::dem drillsim::coupling drillsim::labtest Eigen3::Eigen
  PRIVATE drillsim::util drillsim::h5 drillsim::options nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus Threads::Threads NLopt::nlopt_cxx)
# force_map sweeps across MPI ranks (app/scenes/coupling_mpi.cpp); one process without MPI.
if(MPI_C_FOUND)
  target_link_libraries(drillsim_app PRIVATE MPI::MPI_C)
  target_compile_definitions(drillsim_app PRIVATE DRILLSIM_HAVE_MPI=1)
endif()

# `drillsim plot` finds analysis/plot.py in the source tree it was built from.
target_compile_definitions(drillsim_app PRIVATE DRILLSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(drillsim src/main.cpp)
target_link_libraries(drillsim PRIVATE drillsim::app drillsim::options)
set_target_properties(drillsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
