#pragma once
// Shared builders for the coupling tests: synthetic maps and bits with known answers.
#include "drillsim/coupling/bit_design.hpp"
#include "drillsim/coupling/force_map.hpp"
#include "drillsim/coupling/map_bit_law.hpp"
#include "drillsim/coupling/sweep.hpp"
#include "drillsim/coupling/synthetic.hpp"

#include <cmath>
#include <map>
#include <memory>

namespace drillsim::test {

/// A map of the synthetic law sampled on the given axes (exact values, no noise).
inline coupling::ForceMapData sample_map(const coupling::SyntheticRateLaw& law, const std::vector<double>& v,
                                         const std::vector<double>& d, const std::vector<double>& w = {0.0}) {
  coupling::SweepAxes ax;
  ax.speed_m_s = v;
  ax.doc_m = d;
  ax.wear_m = w;
  std::map<std::size_t, coupling::PointResult> res;
  for (const auto& p : coupling::sweep_points(ax)) res[p.index] = law.run(p);
  return coupling::assemble_map(ax, res, {});
}

/// Linear beyond both speed ends, the origin below the depths and linear above them.
inline coupling::MapOptions extrapolating_speed_doc() {
  coupling::MapOptions o;
  o.speed = {coupling::Extrapolation::Linear, coupling::Extrapolation::Linear};
  o.doc = {coupling::Extrapolation::Origin, coupling::Extrapolation::Linear};
  return o;
}

inline std::vector<double> linspace(double a, double b, int n) {
  std::vector<double> x(n);
  for (int i = 0; i < n; ++i) x[i] = a + (b - a) * i / (n - 1);
  return x;
}

/// N blades with the same cutter radii tiling [0, a] (width a/k each): Σ w s = a, the layout
/// for which the synthetic law reproduces drillstring's CuttingFrictionLaw.
inline coupling::BitDesign tiled_bit(int blades = 5, int per_blade = 7, double a = 0.108, double wear = 0.0) {
  coupling::BitDesign b;
  b.name = "tiled";
  b.radius_m = a;
  b.blades = blades;
  const double w = a / per_blade;
  for (int k = 0; k < blades; ++k)
    for (int j = 0; j < per_blade; ++j) {
      coupling::Cutter c;
      c.radius_m = (j + 0.5) * w;
      c.blade = k;
      c.width_m = w;
      c.wear_flat_m = wear;
      b.cutters.push_back(c);
    }
  return b;
}

inline coupling::BitDesign one_cutter_bit(double r, double w, double share = 1.0) {
  coupling::BitDesign b;
  b.name = "one cutter";
  b.radius_m = 0.108;
  b.blades = 1;
  coupling::Cutter c;
  c.radius_m = r;
  c.width_m = w;
  c.doc_share = share;
  b.cutters.push_back(c);
  return b;
}

}  // namespace drillsim::test
