# coupling: force maps (interpolation, sweep machinery), cutter-to-bit scaling, the map-based
# bit-rock law and operating points. Physics and numerics only: no TOML, no HDF5 (the map file
# and the results file of a sweep are read and written by the app layer).
file(GLOB COUPLING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(drillsim_coupling ${COUPLING_SOURCES})
add_library(drillsim::coupling ALIAS drillsim_coupling)
target_include_directories(drillsim_coupling PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(Threads REQUIRED)
target_link_libraries(drillsim_coupling PUBLIC drillsim::drillstring drillsim::dem Threads::Threads
                      PRIVATE drillsim::options)
