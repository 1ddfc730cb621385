# app: case files (toml++), outputs (HDF5 + summary.json), scenes and the drillsim CLI.
set(HDF5_PREFER_PARALLEL OFF)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus 3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(GSL 2.5 REQUIRED)

# Lab-test evaluation (single-cutter tests: filtering, noise statistics, area of cut, regression);
# no dependency on the case/output layer so that other tools can use it.
file(GLOB LABTEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/labtest/src/*.cpp)
add_library(drillsim_labtest ${LABTEST_SOURCES})
add_library(drillsim::labtest ALIAS drillsim_labtest)
target_include_directories(drillsim_labtest PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/labtest/include
                           PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(drillsim_labtest PRIVATE ${HDF5_DEFINITIONS})
target_link_libraries(drillsim_labtest PUBLIC Eigen3::Eigen
                      PRIVATE GSL::gsl ${HDF5_C_LIBRARIES} drillsim::options)

configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)

file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/scenes/*.cpp)
list(REMOVE_ITEM APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/main.cpp)
add_library(drillsim_app ${APP_SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_library(drillsim::app ALIAS drillsim_app)
# HDF5 and nlohmann_json are PUBLIC so that tests (and tools) can read the outputs back with the
# HDF5 C API and parse summary.json; the app headers themselves do not include them.
target_include_directories(drillsim_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           ${HDF5_INCLUDE_DIRS})
target_compile_definitions(drillsim_app PUBLIC ${HDF5_DEFINITIONS})
target_link_libraries(drillsim_app
  PUBLIC drillsim::drillstring drillsim::dem drillsim::coupling drillsim::labtest Eigen3::Eigen ${HDF5_C_LIBRARIES} nlohmann_json::nlohmann_json
  PRIVATE drillsim::options tomlplusplus::tomlplusplus Threads::Threads)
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
