#pragma once
// The conveyor cut of cases/dem_cut_steady_quick.toml as engine objects, shared by the
// steady-domain and checkpoint tests.
#include "drillsim/dem/dem.hpp"

namespace drillsim::dem::test {

inline const Specimen& quick_rock() {  // the rock of cases/dem_cut_steady_quick.toml
  static const Specimen s = [] {
    SpecimenParams sp;
    sp.width_m = 10e-3;
    sp.height_m = 4e-3;
    sp.seed = 42;
    sp.confining_pressure_Pa = 20.68e6;
    return generate_specimen(sp, cutting_rock_model()).specimen;
  }();
  return s;
}

inline CuttingParams conveyor_params(double cut_m) {
  CuttingParams p;
  p.depth_of_cut_m = 1.3e-3;
  p.speed = CuttingSpeed::direct(3.0);
  p.cut_length_m = cut_m;
  p.sample_every = 50;
  p.steady.skip_distance_m = 0.5e-3;
  p.fields.enabled = false;
  p.cuttings.enabled = true;
  p.conveyor.enabled = true;
  p.conveyor.tile_length_m = 3e-3;
  p.conveyor.ribbon_length_m = 12e-3;
  p.conveyor.behind_m = 4e-3;  // ahead = 10 - 4 = 6 mm: a 3 mm tile + the 2.6 mm margin
  p.conveyor.tile.width_m = 10e-3;
  p.conveyor.tile.height_m = 4e-3;
  p.conveyor.tile.seed = 42;
  p.conveyor.tile.confining_pressure_Pa = 20.68e6;
  return p;
}

}  // namespace drillsim::dem::test
