#include "drillsim/app/run.hpp"
#include "string_case.hpp"
#include "coupling_case.hpp"
#include "dem_case.hpp"

namespace drillsim::app {
void register_cutter_test();  // app/scenes/cutter_test.cpp
void register_dem_cut();      // app/scenes/dem_cut.cpp
void register_dem_cut_series();  // app/scenes/dem_cut_series.cpp
void register_cosim();           // app/scenes/cosim.cpp
coupling::PointRunner make_dem_cut_point_runner(const Case& c, std::string* doc);  // dem_cut.cpp

void register_all_scenes() {
  static bool done = false;
  if (done) return;
  done = true;
  register_string_tables(registry());
  register_string_scenes();
  add_point_runner({"dem_cut", "DEM single cutter (dem_cut scene): one constant-DOC cut per point",
                    {"rock", "specimen", "dem", "cut"}, make_dem_cut_point_runner});
  register_coupling_scenes();  // coupling_scenes.cpp: force_map, torque_curve, bit_compare
  register_dem_scenes();
  register_dem_calibrate();
  register_dem_cut();
  register_dem_cut_series();
  register_cutter_test();
  register_cosim();
}
}  // namespace drillsim::app
