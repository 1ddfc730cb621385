find_package(Catch2 2.13 REQUIRED)
include(Catch)

add_library(drillsim_test_main STATIC main.cpp)
target_link_libraries(drillsim_test_main PUBLIC Catch2::Catch2)

# One test executable per module; every TEST_CASE becomes a CTest test.
file(GLOB TEST_DRILLSTRING CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/drillstring/*.cpp)
add_executable(test_drillstring ${TEST_DRILLSTRING})
target_link_libraries(test_drillstring PRIVATE drillsim_test_main drillsim::drillstring drillsim::options)
catch_discover_tests(test_drillstring TEST_PREFIX "drillstring/")

file(GLOB TEST_DEM CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dem/*.cpp)
add_executable(test_dem ${TEST_DEM})
target_link_libraries(test_dem PRIVATE drillsim_test_main drillsim::dem drillsim::options)
catch_discover_tests(test_dem TEST_PREFIX "dem/")

# Coupling: unit tests of coupling/ plus CLI tests of its scenes (map files, force_map sweeps).
file(GLOB TEST_COUPLING CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/coupling/*.cpp)
add_executable(test_coupling ${TEST_COUPLING})
target_link_libraries(test_coupling PRIVATE drillsim_test_main drillsim::coupling drillsim::app drillsim::options)
set(DRILLSIM_TEST_MPIEXEC "")
if(MPI_C_FOUND AND MPIEXEC_EXECUTABLE)
  set(DRILLSIM_TEST_MPIEXEC "${MPIEXEC_EXECUTABLE}")  # the 2-rank sweep test runs only with it
endif()
target_compile_definitions(test_coupling PRIVATE DRILLSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           DRILLSIM_EXE="$<TARGET_FILE:drillsim>" DRILLSIM_MPIEXEC="${DRILLSIM_TEST_MPIEXEC}")
add_dependencies(test_coupling drillsim)
catch_discover_tests(test_coupling TEST_PREFIX "coupling/")

file(GLOB TEST_APP CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp)
if(TEST_APP)
  add_executable(test_app ${TEST_APP})
  target_link_libraries(test_app PRIVATE drillsim_test_main drillsim::app drillsim::options)
  target_compile_definitions(test_app PRIVATE DRILLSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                             DRILLSIM_EXE="$<TARGET_FILE:drillsim>")
  add_dependencies(test_app drillsim)
  catch_discover_tests(test_app TEST_PREFIX "app/")
endif()
