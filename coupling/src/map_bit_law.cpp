#include "drillsim/coupling/map_bit_law.hpp"

#include "drillsim/coupling/operating_point.hpp"
#include "drillsim/util/text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace drillsim::coupling {

using util::num;

MapBitLaw::MapBitLaw(std::shared_ptr<const CutterForceModel> forces, BitDesign bit, MapLawOptions opt, std::string name)
    : forces_(std::move(forces)), bit_(std::move(bit)), opt_(opt), name_(std::move(name)) {
  if (!forces_) throw std::invalid_argument("map bit law: no cutter-force model");
  validate(bit_);
  if (!(opt_.regularisation_rad_s >= 0)) throw std::invalid_argument("map bit law: regularisation must be >= 0");
  for (std::size_t i = 0; i < bit_.cutters.size(); ++i) {
    const Cutter& c = bit_.cutters[i];
    if (!forces_->has_wear_axis() && std::abs(c.wear_flat_m - forces_->wear_for_all_m()) > 1e-9)
      throw std::invalid_argument("bit '" + bit_.name + "': cutter " + std::to_string(i + 1) + " has a wear flat of " +
                                  num(c.wear_flat_m) + " m, but the force map has no wear axis (it was made at " +
                                  num(forces_->wear_for_all_m()) + " m); use a map with a wear axis covering it");
    const double s = bit_.share(c);
    auto same = [&](const Group& g) { return g.radius_m == c.radius_m && g.share == s && g.wear_m == c.wear_flat_m; };
    auto it = std::find_if(groups_.begin(), groups_.end(), same);
    if (it == groups_.end()) {
      groups_.push_back({c.radius_m, s, c.wear_flat_m, 0.0, {}});
      it = groups_.end() - 1;
    }
    it->width_m += c.width_m;
    it->cutters.push_back(static_cast<int>(i));
  }
}

BitLoadDetail MapBitLaw::eval(double omega, double doc, bool want_se) const {
  BitLoadDetail out;
  if (!(doc > 0)) return out;  // off bottom
  const double eps = opt_.regularisation_rad_s;
  const double a = eps > 0 ? std::sqrt(omega * omega + eps * eps) : std::abs(omega);
  const double da = eps > 0 ? omega / a : (omega > 0 ? 1.0 : (omega < 0 ? -1.0 : 0.0));
  double dsgn = 0;
  const double sgn = ds::smooth_sign(omega, eps, &dsgn);
  double T = 0, Tv = 0, Td = 0, W = 0, Wv = 0, Wd = 0, Tse = 0, Wse = 0;
  // Coverage: the data ranges (not the extrapolated ones), with a relative tolerance for nodes.
  const Range rv = forces_->speed_data_range(), rd = forces_->doc_data_range(), rl = forces_->wear_data_range();
  const bool wear_axis = forces_->has_wear_axis();
  auto below = [](double x, const Range& r) { return x < r.lo * (1 - 1e-9); };
  auto above = [](double x, const Range& r) { return x > r.hi * (1 + 1e-9); };
  MapCoverage& cov = out.coverage;
  double Tabs = 0, Wabs = 0;
  for (const Group& g : groups_) {
    const double v = g.radius_m * a, dc = g.share * doc;
    CutterForces F;
    try {
      F = forces_->at(v, dc, g.wear_m, want_se);
    } catch (const MapRangeError& e) {
      std::string cutters;
      for (std::size_t k = 0; k < g.cutters.size() && k < 6; ++k) cutters += (k ? ", " : "") + std::to_string(g.cutters[k] + 1);
      if (g.cutters.size() > 6) cutters += ", ...";
      throw MapRangeError(std::string(e.what()) + "; bit '" + bit_.name + "' at " + num(omega * 60 / (2 * M_PI)) +
                              " rpm and " + num(doc) + " m/rev: cutter(s) " + cutters + " at r = " + num(g.radius_m) + " m",
                          e.axis(), e.value(), e.lo(), e.hi());
    }
    const double rw = g.radius_m * g.width_m;
    T += rw * F.ft_N_m;
    Tv += rw * F.dft_dv * g.radius_m;
    Td += rw * F.dft_dd * g.share;
    W += g.width_m * F.fn_N_m;
    Wv += g.width_m * F.dfn_dv * g.radius_m;
    Wd += g.width_m * F.dfn_dd * g.share;
    if (want_se) {
      Tse += rw * F.ft_se_N_m;
      Wse += g.width_m * F.fn_se_N_m;
      const double t = std::abs(rw * F.ft_N_m), w = std::abs(g.width_m * F.fn_N_m);
      Tabs += t;
      Wabs += w;
      const bool vl = below(v, rv), vh = above(v, rv), dl = below(dc, rd), dh = above(dc, rd);
      const bool wl = wear_axis && (below(g.wear_m, rl) || above(g.wear_m, rl));
      cov.tob_speed_low += vl ? t : 0;
      cov.tob_speed_high += vh ? t : 0;
      cov.tob_doc_low += dl ? t : 0;
      cov.tob_doc_high += dh ? t : 0;
      cov.tob_wear += wl ? t : 0;
      if (vl || vh || dl || dh || wl) {
        cov.tob_outside += t;
        cov.wob_outside += w;
      }
    }
  }
  if (want_se) {
    for (double* x : {&cov.tob_outside, &cov.tob_speed_low, &cov.tob_speed_high, &cov.tob_doc_low, &cov.tob_doc_high, &cov.tob_wear})
      *x = Tabs > 0 ? *x / Tabs : 0.0;
    cov.wob_outside = Wabs > 0 ? cov.wob_outside / Wabs : 0.0;
  }
  ds::BitLoad& L = out.load;
  L.tob_N_m = sgn * T;
  L.dT_domega = dsgn * T + sgn * Tv * da;
  L.dT_ddoc = sgn * Td;
  L.wob_N = W;
  L.dW_domega = Wv * da;
  L.dW_ddoc = Wd;
  out.tob_se_N_m = Tse;
  out.wob_se_N = Wse;
  return out;
}

ds::BitLoad MapBitLaw::evaluate(double omega, double doc) const { return eval(omega, doc, false).load; }

BitLoadDetail MapBitLaw::evaluate_detail(double omega, double doc) const { return eval(omega, doc, true); }

double MapBitLaw::static_torque_N_m(double doc) const {
  if (!(doc > 0)) return 0.0;
  const double vs = forces_->static_speed_m_s();
  double T = 0;
  for (const Group& g : groups_) T += g.radius_m * g.width_m * forces_->at(vs, g.share * doc, g.wear_m, false).ft_N_m;
  return std::abs(T);
}

Range MapBitLaw::doc_range() const {
  const Range r = forces_->doc_range();
  Range out{0.0, std::numeric_limits<double>::infinity()};
  for (const Group& g : groups_) {
    out.lo = std::max(out.lo, r.lo / g.share);
    out.hi = std::min(out.hi, r.hi / g.share);
  }
  return out;
}

Range MapBitLaw::omega_range() const {
  const Range r = forces_->speed_range();
  Range out{0.0, std::numeric_limits<double>::infinity()};
  for (const Group& g : groups_) {
    if (g.radius_m <= 0) continue;  // a centre cutter does not move
    out.lo = std::max(out.lo, r.lo / g.radius_m);
    out.hi = std::min(out.hi, r.hi / g.radius_m);
  }
  return out;
}

double MapBitLaw::doc_for_wob(double omega, double wob) const { return solve_at_wob(*this, omega, wob).doc_m; }

std::vector<std::string> geometry_mismatches(const BitDesign& bit, const Provenance& map) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < bit.cutters.size(); ++i) {
    const Cutter& c = bit.cutters[i];
    if (std::isfinite(map.back_rake_deg) && std::abs(c.back_rake_deg - map.back_rake_deg) > 0.5)
      out.push_back("cutter " + std::to_string(i + 1) + ": back rake " + num(c.back_rake_deg) + " deg, map made at " +
                    num(map.back_rake_deg) + " deg");
    if (std::isfinite(map.chamfer_m) && std::abs(c.chamfer_m - map.chamfer_m) > 1e-5)
      out.push_back("cutter " + std::to_string(i + 1) + ": chamfer " + num(c.chamfer_m) + " m, map made at " +
                    num(map.chamfer_m) + " m");
  }
  return out;
}

}  // namespace drillsim::coupling
