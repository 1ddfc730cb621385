find_package(Catch2 2.13 REQUIRED)
include(Catch)
# Tests that read the outputs back use the HDF5 C API and nlohmann_json themselves.
set(HDF5_PREFER_PARALLEL OFF)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3 REQUIRED)
add_library(drillsim_test_outputs INTERFACE)
target_include_directories(drillsim_test_outputs INTERFACE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(drillsim_test_outputs INTERFACE ${HDF5_DEFINITIONS})
target_link_libraries(drillsim_test_outputs INTERFACE ${HDF5_C_LIBRARIES} nlohmann_json::nlohmann_json)

add_library(drillsim_test_main STATIC main.cpp)
target_link_libraries(drillsim_test_main PUBLIC Catch2::Catch2)

# One test executable per library; every TEST_CASE becomes a CTest test named <prefix>/<name>.
# Executables that run drillsim (CLI tests) know its path and the source tree.
function(drillsim_test_executable name prefix)
  cmake_parse_arguments(T "CLI" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE drillsim_test_main ${T_LIBS} drillsim::options)
  if(T_CLI)
    target_compile_definitions(${name} PRIVATE DRILLSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                               DRILLSIM_EXE="$<TARGET_FILE:drillsim>")
    add_dependencies(${name} drillsim)
  endif()
  catch_discover_tests(${name} TEST_PREFIX "${prefix}/")
endfunction()
set(TEST_PARAMS
  params/test_descriptor.cpp)
drillsim_test_executable(test_params params SOURCES ${TEST_PARAMS} LIBS drillsim::dem drillsim::drillstring)

set(TEST_DRILLSTRING
  drillstring/test_hfto_time_run.cpp
  drillstring/test_integrators.cpp
  drillstring/test_large_string.cpp
  drillstring/test_modes.cpp
  drillstring/test_regenerative.cpp
  drillstring/test_stability.cpp
  drillstring/test_time_domain.cpp
  drillstring/test_yield_metrics.cpp)
drillsim_test_executable(test_drillstring drillstring SOURCES ${TEST_DRILLSTRING} LIBS drillsim::drillstring)

set(TEST_DEM
  dem/test_contact.cpp
  dem/test_cutting_control.cpp
  dem/test_cutting_cutter.cpp
  dem/test_cutting_run.cpp
  dem/test_cutting_stats.cpp
  dem/test_engine.cpp
  dem/test_generator.cpp
  dem/test_lab_fits.cpp
  dem/test_lab_tests.cpp
  dem/test_laws.cpp
  dem/test_pressure.cpp
  dem/test_rolling_substeps.cpp
  dem/test_state.cpp
  dem/test_steady_domain.cpp
  dem/test_step_estimate.cpp
  dem/test_bonds.cpp)
drillsim_test_executable(test_dem dem SOURCES ${TEST_DEM} LIBS drillsim::dem)

set(TEST_H5
  h5/test_h5.cpp)
drillsim_test_executable(test_h5 h5 SOURCES ${TEST_H5} LIBS drillsim::h5)

set(TEST_LABTEST
  labtest/test_labtest.cpp)
drillsim_test_executable(test_labtest labtest SOURCES ${TEST_LABTEST} LIBS drillsim::labtest)

# Coupling: unit tests of coupling/ plus CLI tests of its scenes (map files, force_map sweeps).
set(TEST_COUPLING
  coupling/test_bit_law.cpp
  coupling/test_cosim.cpp
  coupling/test_dem_point.cpp
  coupling/test_coupling_cli.cpp
  coupling/test_errors_cli.cpp
  coupling/test_interp.cpp
  coupling/test_operating_point.cpp
  coupling/test_stability_grid.cpp
  coupling/test_sweep.cpp
  coupling/test_uncertainty.cpp
  coupling/test_window_stats.cpp
  coupling/test_worker_pool.cpp)
drillsim_test_executable(test_coupling coupling CLI SOURCES ${TEST_COUPLING}
                         LIBS drillsim::coupling drillsim::app drillsim_test_outputs)
set(DRILLSIM_TEST_MPIEXEC "")
if(MPI_C_FOUND AND MPIEXEC_EXECUTABLE)
  set(DRILLSIM_TEST_MPIEXEC "${MPIEXEC_EXECUTABLE}")  # the 2-rank sweep and cosim tests run only with it
endif()
target_compile_definitions(test_coupling PRIVATE DRILLSIM_MPIEXEC="${DRILLSIM_TEST_MPIEXEC}")

set(TEST_APP
  app/test_cli.cpp
  app/test_cli_reliability.cpp
  app/test_cosim_cli.cpp
  app/test_cutter_test.cpp
  app/test_dem_calibrate.cpp
  app/test_dem_cut.cpp
  app/test_dem_cut_series.cpp
  app/test_dem_cut_steady.cpp
  app/test_dem_lab.cpp
  app/test_honesty.cpp
  app/test_output.cpp
  app/test_report.cpp
  app/test_schema_case.cpp
  app/test_string_large.cpp
  app/test_string_regenerative.cpp
  app/test_string_solver.cpp)
drillsim_test_executable(test_app app CLI SOURCES ${TEST_APP} LIBS drillsim::app drillsim::h5 drillsim_test_outputs)
target_compile_definitions(test_app PRIVATE DRILLSIM_MPIEXEC="${DRILLSIM_TEST_MPIEXEC}")

# The installed libraries from another CMake project (find_package(drillsim)).
add_test(NAME "install/find_package(drillsim): a consumer project builds and gets the closed forms"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/run.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
