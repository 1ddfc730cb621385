#include "drillsim/coupling/operating_point.hpp"

#include "drillsim/coupling/map_bit_law.hpp"
#include "drillsim/util/text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace drillsim::coupling {

using util::num;

namespace {
constexpr double kRadToRpm = 60.0 / (2.0 * M_PI);
}  // namespace

OperatingPoint solve_at_wob(const ds::BitRockLaw& law, double omega, double wob, Range doc, const WobSolveOptions& opt) {
  OperatingPoint P;
  P.omega_rad_s = omega;
  P.wob_N = wob;
  if (!(wob > 0)) return P;  // off bottom
  auto W = [&](double d) { return law.evaluate(omega, d); };
  // Bracket: W(d) increases with d. An infinite end is found by doubling (to ±10 m/rev).
  double lo = doc.lo, hi = doc.hi;
  if (!std::isfinite(lo)) {
    lo = -1e-4;
    while (W(lo).wob_N > wob && lo > -10.0) lo *= 2;
  }
  const double lo0 = lo;
  ds::BitLoad Llo = W(lo);
  if (!std::isfinite(hi)) {
    hi = std::max(lo, 1e-4);
    ds::BitLoad Lh = W(hi);
    while (Lh.wob_N < wob && hi < 10.0) {
      lo = hi;
      Llo = Lh;
      hi *= 2;
      Lh = W(hi);
    }
  }
  const ds::BitLoad Lhi = W(hi);
  if (wob < Llo.wob_N || wob > Lhi.wob_N)
    throw OperatingPointError("target WOB " + num(wob) + " N at " + num(omega * kRadToRpm) + " rpm is outside what " +
                              law.name() + " gives for depths of cut per revolution in [" + num(lo0) + ", " + num(hi) +
                              "] m: WOB " + num(W(lo0).wob_N) + " to " + num(Lhi.wob_N) + " N");
  // Safeguarded Newton on W(d) − wob (bisection whenever Newton leaves the bracket).
  double d = Lhi.dW_ddoc > 0 ? std::clamp(hi - (Lhi.wob_N - wob) / Lhi.dW_ddoc, lo, hi) : 0.5 * (lo + hi);
  ds::BitLoad L;
  int it = 0;
  for (; it < opt.max_iter; ++it) {
    L = W(d);
    const double f = L.wob_N - wob;
    if (std::abs(f) <= opt.rtol * wob) break;
    (f > 0 ? hi : lo) = d;
    double dn = L.dW_ddoc > 0 ? d - f / L.dW_ddoc : 0.5 * (lo + hi);
    if (!(dn > lo && dn < hi)) dn = 0.5 * (lo + hi);
    if (std::abs(dn - d) <= 1e-15 * std::max(1e-3, std::abs(d))) {
      d = dn;
      L = W(d);
      break;
    }
    d = dn;
  }
  P.doc_m = d;
  P.tob_N_m = L.tob_N_m;
  P.load = L;
  P.iterations = it + 1;
  P.rop_m_s = d * std::abs(omega) / (2 * M_PI);
  P.dd_domega = L.dW_ddoc > 0 ? -L.dW_domega / L.dW_ddoc : 0.0;
  P.slope = L.dT_domega + L.dT_ddoc * P.dd_domega;
  P.dW_domega = 0;
  return P;
}

OperatingPoint solve_at_wob(const MapBitLaw& law, double omega, double wob, const WobSolveOptions& opt) {
  return solve_at_wob(static_cast<const ds::BitRockLaw&>(law), omega, wob, law.doc_range(), opt);
}

OperatingPoint at_rop(const ds::BitRockLaw& law, double omega, double rop) {
  if (!(std::abs(omega) > 0) || !(rop > 0))
    throw OperatingPointError("constant ROP needs a bit speed != 0 and a rate of penetration > 0");
  OperatingPoint P;
  P.omega_rad_s = omega;
  P.rop_m_s = rop;
  const double d = 2 * M_PI * rop / std::abs(omega);
  const ds::BitLoad L = law.evaluate(omega, d);
  P.doc_m = d;
  P.tob_N_m = L.tob_N_m;
  P.wob_N = L.wob_N;
  P.load = L;
  P.dd_domega = -d / omega;  // d(2πV/|Ω|)/dΩ = −d/Ω
  P.slope = L.dT_domega + L.dT_ddoc * P.dd_domega;
  P.dW_domega = L.dW_domega + L.dW_ddoc * P.dd_domega;
  return P;
}

EsPoint es_point(double tob, double wob, double a, double d) {
  if (!(d > 0) || !(a > 0)) return {std::nan(""), std::nan("")};
  return {2 * std::abs(tob) / (a * a * d), wob / (a * d)};
}

}  // namespace drillsim::coupling
