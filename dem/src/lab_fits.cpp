// Evaluation of the DEM lab tests and cut series (drillsim/dem/lab_fits.hpp).
#include "drillsim/dem/lab_fits.hpp"
#include "drillsim/dem/pressure.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace drillsim::dem {

double ls_slope(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = std::min(x.size(), y.size());
  if (n < 2) return std::numeric_limits<double>::quiet_NaN();
  double mx = 0, my = 0;
  for (std::size_t k = 0; k < n; ++k) mx += x[k], my += y[k];
  mx /= static_cast<double>(n), my /= static_cast<double>(n);
  double sxy = 0, sxx = 0;
  for (std::size_t k = 0; k < n; ++k) sxy += (x[k] - mx) * (y[k] - my), sxx += (x[k] - mx) * (x[k] - mx);
  return sxx > 0 ? sxy / sxx : std::numeric_limits<double>::quiet_NaN();
}

CurveMetrics curve_metrics(const std::vector<double>& ea, const std::vector<double>& q, const std::vector<double>& el) {
  CurveMetrics m;
  const std::size_t n = std::min(ea.size(), q.size());
  if (n < 3) return m;
  m.peak_index = static_cast<std::size_t>(std::max_element(q.begin(), q.begin() + static_cast<long>(n)) - q.begin());
  m.peak_q_Pa = q[m.peak_index];
  m.peak_strain = ea[m.peak_index];
  if (!(m.peak_q_Pa > 0) || m.peak_index < 2) return m;
  // Secant E50: first crossing of 0.5 q_peak on the way up, interpolated linearly.
  const double half = 0.5 * m.peak_q_Pa;
  for (std::size_t k = 1; k <= m.peak_index; ++k)
    if (q[k] >= half) {
      const double t = q[k] > q[k - 1] ? (half - q[k - 1]) / (q[k] - q[k - 1]) : 1.0;
      const double e50 = ea[k - 1] + t * (ea[k] - ea[k - 1]);
      m.secant_modulus_Pa = e50 > 0 ? half / e50 : std::numeric_limits<double>::quiet_NaN();
      break;
    }
  std::vector<double> x, y, l;
  for (std::size_t k = 0; k <= m.peak_index; ++k)
    if (q[k] >= kTangentLo * m.peak_q_Pa && q[k] <= kTangentHi * m.peak_q_Pa) {
      x.push_back(ea[k]);
      y.push_back(q[k]);
      if (k < el.size()) l.push_back(-el[k]);
    }
  m.window_points = x.size();
  m.tangent_modulus_Pa = ls_slope(x, y);
  m.poisson_ratio = l.size() == x.size() ? ls_slope(x, l) : std::numeric_limits<double>::quiet_NaN();
  m.valid = std::isfinite(m.secant_modulus_Pa) && std::isfinite(m.tangent_modulus_Pa);
  return m;
}

MohrCoulombFit fit_mohr_coulomb(const std::vector<double>& s3, const std::vector<double>& s1) {
  MohrCoulombFit f;
  const std::size_t n = std::min(s3.size(), s1.size());
  f.points = n;
  const double b = ls_slope(std::vector<double>(s3.begin(), s3.begin() + static_cast<long>(n)),
                            std::vector<double>(s1.begin(), s1.begin() + static_cast<long>(n)));
  if (!std::isfinite(b)) return f;
  double m3 = 0, m1 = 0;
  for (std::size_t k = 0; k < n; ++k) m3 += s3[k], m1 += s1[k];
  m3 /= static_cast<double>(n), m1 /= static_cast<double>(n);
  f.slope = b;
  f.intercept_Pa = m1 - b * m3;
  double r2 = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double r = s1[k] - (f.intercept_Pa + b * s3[k]);
    r2 += r * r;
  }
  f.residual_rms_Pa = std::sqrt(r2 / static_cast<double>(n));
  if (b > 1.0) {
    const double sphi = (b - 1.0) / (b + 1.0);
    f.friction_angle_deg = std::asin(sphi) * 180.0 / std::numbers::pi;
    f.cohesion_Pa = f.intercept_Pa / (2.0 * std::sqrt(b));
    f.valid = true;
  }
  return f;
}

double specimen_width(const Particles& p, double probe_radius_m, double band) {
  const std::size_t n = p.size();
  if (n == 0) return 0.0;
  double y0 = std::numeric_limits<double>::infinity(), y1 = -y0, x0 = y0, x1 = -y0;
  for (std::size_t i = 0; i < n; ++i) {
    y0 = std::min(y0, p.y[i] - p.radius[i]), y1 = std::max(y1, p.y[i] + p.radius[i]);
    x0 = std::min(x0, p.x[i] - p.radius[i]), x1 = std::max(x1, p.x[i] + p.radius[i]);
  }
  const double ym = 0.5 * (y0 + y1), half = band * (y1 - y0), xm = 0.5 * (x0 + x1);
  SurfaceChainParams sp;
  sp.probe_radius_m = probe_radius_m;
  const auto chains = detect_surface_chains(p.x, p.y, p.radius, sp);
  const SurfaceChain* best = nullptr;
  for (const auto& c : chains)
    if (!best || c.particles.size() > best->particles.size()) best = &c;
  double sl = 0, sr = 0;
  std::size_t nl = 0, nr = 0;
  auto take = [&](std::size_t i) {
    if (std::abs(p.y[i] - ym) > half) return;
    if (p.x[i] < xm) sl += p.x[i] - p.radius[i], ++nl;
    else sr += p.x[i] + p.radius[i], ++nr;
  };
  if (best) {
    // A particle can appear twice on a chain (a neck walked out and back); count it once.
    std::vector<std::uint32_t> ids(best->particles.begin(), best->particles.end());
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    for (auto i : ids) take(i);
  }
  if (nl == 0 || nr == 0) return x1 - x0;
  return sr / static_cast<double>(nr) - sl / static_cast<double>(nl);
}

Trend fit_trend(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& s, double z_min) {
  Trend t;
  const std::size_t n = x.size();
  if (n < 2) return t;
  double sw = 0, swx = 0, swy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(s[i] > 0) || !std::isfinite(y[i])) return t;
    const double w = 1.0 / (s[i] * s[i]);
    sw += w;
    swx += w * x[i];
    swy += w * y[i];
  }
  const double xm = swx / sw, ym = swy / sw;
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = 1.0 / (s[i] * s[i]);
    sxx += w * (x[i] - xm) * (x[i] - xm);
    sxy += w * (x[i] - xm) * (y[i] - ym);
  }
  if (!(sxx > 0)) return t;
  t.slope = sxy / sxx;
  t.slope_se = 1.0 / std::sqrt(sxx);
  if (n > 2) {
    double chi2 = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double r = (y[i] - (ym + t.slope * (x[i] - xm))) / s[i];
      chi2 += r * r;
    }
    t.chi2_dof = chi2 / static_cast<double>(n - 2);
    if (t.chi2_dof > 1) t.slope_se *= std::sqrt(t.chi2_dof);
  }
  const auto lo = static_cast<std::size_t>(std::min_element(x.begin(), x.end()) - x.begin());
  const auto hi = static_cast<std::size_t>(std::max_element(x.begin(), x.end()) - x.begin());
  t.first = y[lo];
  t.first_se = s[lo];
  t.last = y[hi];
  t.last_se = s[hi];
  t.rel_change = (t.last - t.first) / t.first;
  t.rel_change_se = std::abs(t.last / t.first) * std::hypot(t.last_se / t.last, t.first_se / t.first);
  t.z = t.slope / t.slope_se;
  t.verdict = t.z > z_min ? "rises" : t.z < -z_min ? "falls" : "no trend";
  return t;
}

ReplicateMean replicate_mean(const std::vector<double>& x, const std::vector<double>& s) {
  ReplicateMean r;
  if (x.empty()) return r;
  double sum = 0, s2 = 0;
  for (std::size_t i = 0; i < x.size(); ++i) sum += x[i], s2 += s[i] * s[i];
  const double n = static_cast<double>(x.size());
  r.mean = sum / n;
  r.se = std::sqrt(s2) / n;
  if (x.size() >= 2) {
    double v = 0;
    for (double xi : x) v += (xi - r.mean) * (xi - r.mean);
    r.spread_se = std::sqrt(v / (n - 1) / n);
    r.se = std::max(r.se, r.spread_se);
  }
  return r;
}

}  // namespace drillsim::dem
