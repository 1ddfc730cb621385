# coupling: force maps (interpolation, sweep machinery), cutter-to-bit scaling, the map-based
# bit-rock law and operating points. Physics and numerics only: no TOML, no HDF5 (the map file
# and the results file of a sweep are read and written by the app layer).
set(COUPLING_SOURCES
  src/bit_design.cpp
  src/cosim.cpp
  src/dem_point.cpp
  src/force_map.cpp
  src/hermite.cpp
  src/map_bit_law.cpp
  src/operating_point.cpp
  src/stability_grid.cpp
  src/sweep.cpp
  src/synthetic.cpp
  src/uncertainty.cpp
  src/window_stats.cpp
  src/worker_pool.cpp)
drillsim_add_library(coupling ${COUPLING_SOURCES})
find_package(Threads REQUIRED)
target_link_libraries(drillsim_coupling PUBLIC drillsim::drillstring drillsim::dem drillsim::util Threads::Threads
                      PRIVATE drillsim::options)
