cmake_minimum_required(VERSION 3.25)
project(drillsim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DRILLSIM_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(DRILLSIM_BUILD_TESTS "Build the test suite" ON)
option(DRILLSIM_BUILD_BENCH "Build the benchmarks" ON)

include(GNUInstallDirs)
include(cmake/options.cmake)
include(cmake/version.cmake)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(Boost 1.74 REQUIRED)
# Sparse eigen solvers of large drill strings (Lanczos / shift-invert Arnoldi; header-only).
find_package(Spectra 1.0 REQUIRED)
# Optional: force_map sweeps across MPI ranks (OpenMPI); without it the sweep uses threads only.
option(DRILLSIM_USE_MPI "Distribute force_map sweeps over MPI ranks when MPI is found" ON)
if(DRILLSIM_USE_MPI)
  find_package(MPI COMPONENTS C)
endif()

add_subdirectory(util)
add_subdirectory(params)
add_subdirectory(dem)
add_subdirectory(drillstring)
add_subdirectory(coupling)
add_subdirectory(h5)
add_subdirectory(app)

# Install: the physics libraries for other CMake projects (find_package(drillsim): targets
# drillsim::util, drillsim::params, drillsim::dem, drillsim::drillstring, drillsim::coupling, drillsim::labtest), the drillsim
# executable, and the analysis scripts `drillsim plot` runs.
include(CMakePackageConfigHelpers)
install(TARGETS drillsim_util drillsim_params drillsim_dem drillsim_drillstring drillsim_coupling drillsim_h5 drillsim_labtest drillsim_options
        EXPORT drillsimTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY util/include/ params/include/ dem/include/ drillstring/include/ coupling/include/ h5/include/ app/labtest/include/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT drillsimTargets NAMESPACE drillsim:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/drillsim)
configure_package_config_file(cmake/drillsimConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/drillsimConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/drillsim)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/drillsimConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/drillsimConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/drillsimConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/drillsim)
install(TARGETS drillsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY analysis/ DESTINATION ${CMAKE_INSTALL_DATADIR}/drillsim/analysis FILES_MATCHING PATTERN "*.py")

if(DRILLSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DRILLSIM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
