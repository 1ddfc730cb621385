#include "drillsim/coupling/uncertainty.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace drillsim::coupling {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

const ForceMap& force_map_of(const MapBitLaw& law) {
  const auto* m = dynamic_cast<const ForceMap*>(&law.forces());
  if (!m) throw std::invalid_argument("map errors: the bit law's cutter forces are not a force map");
  return *m;
}

double rho_at(const std::vector<double>& rho, std::size_t k) { return rho.empty() ? 0.0 : rho[k]; }

// Inverse of the standard normal distribution function (Acklam's rational approximation,
// relative error 1.15e-9, refined by one Halley step on erfc).
double normal_quantile(double p) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01,  -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00, 3.754408661907416e+00};
  double x;
  if (p < 0.02425) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) / ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p > 1 - 0.02425) {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) / ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  }
  const double e = normal_cdf(x) - p, u = e * std::sqrt(2 * M_PI) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}
}  // namespace

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

double covariance(const Sensitivity& a, const Sensitivity& b, const std::vector<double>& rho) {
  if (a.ft.size() != b.ft.size() || a.fn.size() != b.fn.size() || a.ft.size() != a.fn.size())
    throw std::invalid_argument("covariance: sensitivities of different maps");
  double s = 0;
  for (std::size_t k = 0; k < a.ft.size(); ++k)
    s += a.ft[k] * b.ft[k] + a.fn[k] * b.fn[k] + rho_at(rho, k) * (a.ft[k] * b.fn[k] + a.fn[k] * b.ft[k]);
  return s;
}

double variance(const Sensitivity& a, const std::vector<double>& rho) { return std::max(0.0, covariance(a, a, rho)); }

std::shared_ptr<MapBitLaw> law_on(const MapBitLaw& law, ForceMapData data) {
  const ForceMap& fm = force_map_of(law);
  auto forces = std::make_shared<ForceMap>(std::move(data), fm.options());
  return std::make_shared<MapBitLaw>(forces, law.bit(), law.options(), law.name());
}

MapLawErrors::MapLawErrors(const MapBitLaw& law, double step_se) : h_(step_se) {
  if (!(h_ > 0)) throw std::invalid_argument("map errors: the node step must be > 0");
  const ForceMapData& d = force_map_of(law).data();
  nodes_ = d.size();
  rho_ = d.ft_fn_corr;
  nominal_ = law_on(law, d);
  for (std::size_t k = 0; k < nodes_; ++k)
    for (bool fn : {false, true}) {
      const double se = fn ? d.fn_se_N_m[k] : d.ft_se_N_m[k];
      if (!(se > 0)) continue;
      Shifted s{k, fn, se, nullptr, nullptr};
      for (double sign : {1.0, -1.0}) {
        ForceMapData q = d;
        (fn ? q.fn_N_m : q.ft_N_m)[k] += sign * h_ * se;
        (sign > 0 ? s.plus : s.minus) = law_on(law, std::move(q));
      }
      pert_.push_back(std::move(s));
    }
}

template <class Solve>
PointErrors MapLawErrors::evaluate(const Solve& solve, bool at_wob) const {
  PointErrors E;
  E.point = solve(*nominal_);
  for (Sensitivity* s : {&E.tob, &E.slope, &E.doc, &E.wob}) {
    s->ft.assign(nodes_, 0.0);
    s->fn.assign(nodes_, 0.0);
  }
  for (const Shifted& s : pert_) {
    const OperatingPoint p = solve(*s.plus), m = solve(*s.minus);
    // a = SE · ∂q/∂F = (q(+h SE) − q(−h SE)) / (2h)
    auto put = [&](Sensitivity& S, double qp, double qm) { (s.fn ? S.fn : S.ft)[s.node] = (qp - qm) / (2 * h_); };
    put(E.tob, p.tob_N_m, m.tob_N_m);
    put(E.slope, p.slope, m.slope);
    put(E.doc, p.doc_m, m.doc_m);
    put(E.wob, p.wob_N, m.wob_N);
  }
  E.tob_se_N_m = std::sqrt(variance(E.tob, rho_));
  E.slope_se = std::sqrt(variance(E.slope, rho_));
  E.doc_se_m = at_wob ? std::sqrt(variance(E.doc, rho_)) : 0.0;
  E.wob_se_N = at_wob ? 0.0 : std::sqrt(variance(E.wob, rho_));
  return E;
}

PointErrors MapLawErrors::at_wob(double omega, double wob) const {
  return evaluate([&](const MapBitLaw& l) { return solve_at_wob(l, omega, wob); }, true);
}

PointErrors MapLawErrors::at_rop(double omega, double rop) const {
  return evaluate([&](const MapBitLaw& l) { return coupling::at_rop(l, omega, rop); }, false);
}

ForceMapData map_realisation(const ForceMapData& m, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  // Box–Muller on 53-bit uniforms (std::normal_distribution differs between libraries).
  auto uniform = [&] { return (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53; };
  auto pair = [&](double& z1, double& z2) {
    const double r = std::sqrt(-2 * std::log(uniform())), t = 2 * M_PI * uniform();
    z1 = r * std::cos(t);
    z2 = r * std::sin(t);
  };
  ForceMapData out = m;
  for (std::size_t k = 0; k < m.size(); ++k) {
    double z1, z2;
    pair(z1, z2);
    const double rho = rho_at(m.ft_fn_corr, k);
    out.ft_N_m[k] += m.ft_se_N_m[k] * z1;
    out.fn_N_m[k] += m.fn_se_N_m[k] * (rho * z1 + std::sqrt(std::max(0.0, 1 - rho * rho)) * z2);
  }
  return out;
}

double replicates_for(double se, double target) {
  if (!(target > 0)) return kInf;
  return std::max(1.0, std::ceil((se / target) * (se / target)));
}

SlopeShiftLaw::SlopeShiftLaw(std::shared_ptr<const ds::BitRockLaw> base) : base_(std::move(base)) {
  if (!base_) throw std::invalid_argument("slope shift: no bit law");
}

ds::BitLoad SlopeShiftLaw::evaluate(double omega, double doc) const {
  ds::BitLoad L = base_->evaluate(omega, doc);
  if (doc > 0) L.dT_domega += delta_;  // off bottom nothing acts
  return L;
}

InstabilityProbability instability_probability(const std::function<double(double)>& g, double g0, double sigma,
                                               const InstabilityOptions& opt) {
  InstabilityProbability r;
  if (!(sigma > 0)) {
    r.p_unstable = g0 >= 0 ? 1.0 : 0.0;
    r.critical_shift = g0 >= 0 ? kInf : -kInf;
    return r;
  }
  if (std::isfinite(opt.hint) && std::abs(opt.hint) < opt.z_max * sigma) {
    const double e = opt.tol_sigma * sigma;
    const double gl = g(opt.hint - e), gh = gl >= 0 ? g(opt.hint + e) : 0.0;
    r.evaluations = gl >= 0 ? 2 : 1;
    if (gl >= 0 && gh < 0) {
      r.critical_shift = opt.hint;
      r.p_unstable = normal_cdf(opt.hint / sigma);
      return r;
    }
  }
  const double a = -opt.z_max * sigma, b = opt.z_max * sigma;
  const double ga = g(a), gb = g(b);
  r.evaluations += 2;
  // One crossing from unstable (steep falling slope) to stable, or none: the sign pattern of
  // (g(a), g0, g(b)) decides. The growth rate itself need not be monotone on the stable side
  // (the bit's damping has an optimum), only its sign matters.
  const bool ua = ga >= 0, u0 = g0 >= 0, ub = gb >= 0;
  r.monotone = (ua || !u0) && (u0 || !ub);  // no stable-unstable-stable or unstable-stable-unstable
  if (r.monotone && !ub && !ua) {  // stable across ±z_max σ (and at 0)
    r.p_unstable = 0.0;
    r.critical_shift = -kInf;
    return r;
  }
  if (r.monotone && ub) {  // unstable across (ua, u0 hold too)
    r.p_unstable = 1.0;
    r.critical_shift = kInf;
    return r;
  }
  if (r.monotone) {
    // Bracket [lo, hi] with g(lo) ≥ 0 > g(hi), narrowed by the nominal point.
    double lo = a, glo = ga, hi = b, ghi = gb;
    if (u0) { lo = 0; glo = g0; } else { hi = 0; ghi = g0; }
    int side = 0;
    for (int it = 0; it < 100 && hi - lo > opt.tol_sigma * sigma; ++it) {
      double x = (lo * ghi - hi * glo) / (ghi - glo);  // regula falsi, Illinois-weighted
      if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
      const double gx = g(x);
      ++r.evaluations;
      if (gx >= 0) {
        lo = x; glo = gx;
        if (side == 1) ghi *= 0.5;
        side = 1;
      } else {
        hi = x; ghi = gx;
        if (side == -1) glo *= 0.5;
        side = -1;
      }
    }
    r.critical_shift = 0.5 * (lo + hi);
    r.p_unstable = normal_cdf(r.critical_shift / sigma);
    return r;
  }
  // Not monotone in δ: equal-probability quantiles.
  int unstable = 0;
  for (int k = 0; k < opt.quadrature; ++k) {
    const double z = normal_quantile((k + 0.5) / opt.quadrature);
    unstable += g(z * sigma) >= 0 ? 1 : 0;
    ++r.evaluations;
  }
  r.p_unstable = static_cast<double>(unstable) / opt.quadrature;
  r.critical_shift = std::nan("");
  return r;
}

SlopeErrors::SlopeErrors(const MapBitLaw& law, const SlopeErrorOptions& opt) : lin_(law), opt_(opt) {
  if (opt_.sampled && opt_.samples < 2) throw std::invalid_argument("slope errors: sampling needs at least 2 samples");
  if (!opt_.sampled || !lin_.has_errors()) return;
  const ForceMapData& d = force_map_of(law).data();
  for (int r = 0; r < opt_.samples; ++r) real_.push_back(law_on(law, map_realisation(d, opt_.seed + 1 + static_cast<std::uint64_t>(r))));
}

SlopeErrors::AtPoint SlopeErrors::at_wob(double omega, double wob) const {
  AtPoint a;
  const PointErrors e = lin_.at_wob(omega, wob);
  a.point = e.point;
  a.slope_se = e.slope_se;
  a.tob_se_N_m = e.tob_se_N_m;
  a.doc_se_m = e.doc_se_m;
  a.coverage = lin_.law().evaluate_detail(omega, e.point.doc_m).coverage;
  if (real_.empty()) return a;
  double s2 = 0, t2 = 0, d2 = 0;
  for (const auto& l : real_) {
    try {
      const OperatingPoint p = solve_at_wob(*l, omega, wob);
      a.shifts.push_back(p.slope - e.point.slope);
      s2 += (p.slope - e.point.slope) * (p.slope - e.point.slope);
      t2 += (p.tob_N_m - e.point.tob_N_m) * (p.tob_N_m - e.point.tob_N_m);
      d2 += (p.doc_m - e.point.doc_m) * (p.doc_m - e.point.doc_m);
    } catch (const OperatingPointError&) {
      ++a.out_of_reach;
    }
  }
  const double n = static_cast<double>(a.shifts.size());
  if (n >= 2) {
    // Spread about the nominal point (the quantity the verdict is about), not about the mean.
    a.slope_se = std::sqrt(s2 / n);
    a.tob_se_N_m = std::sqrt(t2 / n);
    a.doc_se_m = std::sqrt(d2 / n);
  }
  return a;
}

InstabilityProbability SlopeErrors::probability(const AtPoint& a, const std::function<double(double)>& g, double g0,
                                                const InstabilityOptions& opt) const {
  InstabilityProbability r = instability_probability(g, g0, a.slope_se, opt);
  if (a.shifts.empty() || !(a.slope_se > 0)) return r;
  // The samples may reach beyond ±z_max σ: widen the verdicts at the ends to the samples.
  double lo = a.shifts.front(), hi = lo;
  for (double x : a.shifts) {
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  if (r.monotone && ((r.critical_shift == -kInf && lo < -opt.z_max * a.slope_se) ||
                     (r.critical_shift == kInf && hi > opt.z_max * a.slope_se))) {
    InstabilityOptions wide = opt;
    wide.z_max = std::max(std::abs(lo), std::abs(hi)) / a.slope_se * 1.01;
    InstabilityProbability w = instability_probability(g, g0, a.slope_se, wide);
    w.evaluations += r.evaluations;
    r = w;
  }
  if (r.monotone) {
    std::size_t below = 0;
    for (double x : a.shifts) below += x <= r.critical_shift ? 1 : 0;
    r.p_unstable = static_cast<double>(below) / static_cast<double>(a.shifts.size());
    return r;
  }
  std::size_t unstable = 0;
  for (double x : a.shifts) {
    unstable += g(x) >= 0 ? 1 : 0;
    ++r.evaluations;
  }
  r.p_unstable = static_cast<double>(unstable) / static_cast<double>(a.shifts.size());
  return r;
}

PointVerdict point_verdict(ds::StabilityAnalyzer& an, SlopeShiftLaw& law, const SlopeErrors* E, double rpm, double wob,
                           double slope, double g0, double critical_slope_hint) {
  PointVerdict v;
  v.p_unstable = g0 >= 0 ? 1.0 : 0.0;
  v.critical_slope = std::nan("");
  v.critical_shift = g0 >= 0 ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
  if (!E) return v;
  const auto a = E->at_wob(rpm * (2 * M_PI / 60), wob);
  v.slope_se = a.slope_se;
  v.tob_se = a.tob_se_N_m;
  v.coverage = a.coverage.tob_outside;
  auto g = [&](double d) {
    law.set_shift(d);
    const double r = an.at(rpm, wob).max_growth_rate;
    law.set_shift(0.0);
    return r;
  };
  InstabilityOptions o;
  o.hint = critical_slope_hint - slope;  // tried first (two evaluations), NaN: none
  const InstabilityProbability P = E->probability(a, g, g0, o);
  v.p_unstable = P.p_unstable;
  v.critical_slope = slope + P.critical_shift;
  v.critical_shift = P.critical_shift;
  v.evaluations = P.evaluations;
  v.monotone = P.monotone;
  return v;
}


}  // namespace drillsim::coupling
