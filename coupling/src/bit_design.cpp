#include "drillsim/coupling/bit_design.hpp"
#include "drillsim/util/text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace drillsim::coupling {

using util::num;

namespace {
std::string who(const BitDesign& b, std::size_t i) {
  const Cutter& c = b.cutters[i];
  return "bit '" + b.name + "': cutter " + std::to_string(i + 1) + " (blade " + std::to_string(c.blade) +
         ", r = " + num(c.radius_m) + " m)";
}
}  // namespace

double BitDesign::coverage() const {
  double s = 0;
  for (const Cutter& c : cutters) s += c.width_m * share(c);
  return radius_m > 0 ? s / radius_m : 0.0;
}

void validate(const BitDesign& b) {
  const std::string bit = "bit '" + b.name + "'";
  if (!(b.radius_m > 0) || !std::isfinite(b.radius_m))
    throw BitDesignError(bit + ": radius_m = " + num(b.radius_m) + " must be > 0");
  if (b.blades < 1) throw BitDesignError(bit + ": blades = " + std::to_string(b.blades) + " must be >= 1");
  if (b.cutters.empty()) throw BitDesignError(bit + ": has no cutters");
  for (std::size_t i = 0; i < b.cutters.size(); ++i) {
    const Cutter& c = b.cutters[i];
    if (!std::isfinite(c.radius_m) || c.radius_m < 0)
      throw BitDesignError(who(b, i) + ": radius " + num(c.radius_m) + " m is negative (allowed: 0 to the bit radius " +
                           num(b.radius_m) + " m)");
    if (c.radius_m > b.radius_m * (1 + 1e-12))
      throw BitDesignError(who(b, i) + ": radius lies beyond the bit radius " + num(b.radius_m) + " m");
    if (!(c.width_m > 0) || !std::isfinite(c.width_m))
      throw BitDesignError(who(b, i) + ": engagement width " + num(c.width_m) + " m must be > 0");
    if (c.blade < 0 || c.blade >= b.blades)
      throw BitDesignError(who(b, i) + ": blade index " + std::to_string(c.blade) + " outside [0, " +
                           std::to_string(b.blades - 1) + "]");
    if (!(c.back_rake_deg >= 0 && c.back_rake_deg < 90))
      throw BitDesignError(who(b, i) + ": back rake " + num(c.back_rake_deg) + " deg outside [0, 90)");
    if (!(c.chamfer_m >= 0)) throw BitDesignError(who(b, i) + ": chamfer " + num(c.chamfer_m) + " m is negative");
    if (!(c.wear_flat_m >= 0)) throw BitDesignError(who(b, i) + ": wear flat " + num(c.wear_flat_m) + " m is negative");
    if (!(c.doc_share >= 0 && c.doc_share <= 1))
      throw BitDesignError(who(b, i) + ": doc_share " + num(c.doc_share) + " outside [0, 1] (0 = 1/blades)");
  }
  // Overlap on one blade: sort that blade's cutters by radius and compare neighbours.
  for (int blade = 0; blade < b.blades; ++blade) {
    std::vector<std::size_t> on;
    for (std::size_t i = 0; i < b.cutters.size(); ++i)
      if (b.cutters[i].blade == blade) on.push_back(i);
    std::sort(on.begin(), on.end(), [&](std::size_t x, std::size_t y) { return b.cutters[x].radius_m < b.cutters[y].radius_m; });
    for (std::size_t k = 1; k < on.size(); ++k) {
      const Cutter &p = b.cutters[on[k - 1]], &q = b.cutters[on[k]];
      const double gap = q.radius_m - p.radius_m, need = 0.5 * (p.width_m + q.width_m);
      if (gap < need - 1e-9)
        throw BitDesignError("bit '" + b.name + "': cutters " + std::to_string(on[k - 1] + 1) + " and " +
                             std::to_string(on[k] + 1) + " on blade " + std::to_string(blade) + " overlap: radii " +
                             num(p.radius_m) + " and " + num(q.radius_m) + " m are " + num(gap) +
                             " m apart, less than half their widths' sum " + num(need) + " m");
    }
  }
}

}  // namespace drillsim::coupling
