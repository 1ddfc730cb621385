// Normality test, spectral peak, straight-line fits (GSL statistics, fit and cdf modules).
#include "drillsim/labtest/stats.hpp"

#include "gsl_util.hpp"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_fit.h>
#include <gsl/gsl_statistics_double.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace drillsim::labtest {

Normality jarque_bera(const Eigen::VectorXd& x) {
  gsl_init();
  Normality r;
  r.n = static_cast<long>(x.size());
  if (r.n < 3) return r;
  const double* d = x.data();
  const auto n = static_cast<std::size_t>(r.n);
  r.mean = gsl_stats_mean(d, 1, n);
  r.sd = gsl_stats_sd_m(d, 1, n, r.mean);
  // Population sd so that gsl_stats_skew_m_sd / kurtosis_m_sd give the moment ratios of JB.
  const double sd_pop = std::sqrt(gsl_stats_variance_with_fixed_mean(d, 1, n, r.mean));
  if (!(sd_pop > 0)) return r;
  r.skewness = gsl_stats_skew_m_sd(d, 1, n, r.mean, sd_pop);
  r.excess_kurtosis = gsl_stats_kurtosis_m_sd(d, 1, n, r.mean, sd_pop);
  r.jarque_bera = static_cast<double>(r.n) / 6.0 *
                  (r.skewness * r.skewness + 0.25 * r.excess_kurtosis * r.excess_kurtosis);
  r.p_value = gsl_cdf_chisq_Q(r.jarque_bera, 2.0);
  return r;
}

Tone spectral_peak(const Psd& p, double f_min, double alpha, double min_dB, int floor_bins) {
  gsl_init();
  Tone t;
  const Eigen::Index nf = p.psd.size();
  t.floor = Eigen::VectorXd::Constant(nf, kNaN);
  Eigen::Index first = 1;  // never DC
  while (first < nf && p.frequency_Hz[first] < f_min) ++first;
  const Eigen::Index m = nf - first;
  t.bins = static_cast<int>(std::max<Eigen::Index>(m, 0));
  if (m < 3 || !(p.dof > 0)) return t;
  const Eigen::Index half = std::max(1, floor_bins / 2);
  std::vector<double> win;
  double best = -1;
  for (Eigen::Index k = first; k < nf; ++k) {
    // The window is shifted (not cut) at the band edges so that it always holds 2 half + 1 bins.
    Eigen::Index lo = std::max(first, k - half), hi = std::min(nf - 1, k + half);
    if (hi - lo < 2 * half) {
      if (lo == first)
        hi = std::min(nf - 1, lo + 2 * half);
      else
        lo = std::max(first, hi - 2 * half);
    }
    win.assign(p.psd.data() + lo, p.psd.data() + hi + 1);
    std::nth_element(win.begin(), win.begin() + static_cast<long>(win.size() / 2), win.end());
    t.floor[k] = win[win.size() / 2];
    const double ratio = t.floor[k] > 0 ? p.psd[k] / t.floor[k] : 0.0;
    if (ratio > best) {
      best = ratio;
      t.peak_frequency_Hz = p.frequency_Hz[k];
    }
  }
  t.peak_to_floor_dB = best > 0 ? 10 * std::log10(best) : -INFINITY;
  // Each PSD bin of Gaussian noise is P chi2_nu / nu; the floor (a median) estimates P times
  // the chi-square median over nu.
  const double q = gsl_cdf_chisq_Qinv(alpha / static_cast<double>(m), p.dof);
  const double med = gsl_cdf_chisq_Pinv(0.5, p.dof);
  t.chance_dB = 10 * std::log10(q / med);
  t.threshold_dB = std::max(t.chance_dB, min_dB);
  t.tone = t.peak_to_floor_dB > t.threshold_dB;
  return t;
}

double t_factor(double confidence, double dof) {
  gsl_init();
  if (!(dof >= 1) || !(confidence > 0 && confidence < 1)) return kNaN;
  return gsl_cdf_tdist_Pinv(0.5 * (1.0 + confidence), dof);
}

double LineFit::slope_ci_half(double confidence) const {
  return t_factor(confidence, static_cast<double>(dof)) * slope_se;
}

double LineFit::intercept_ci_half(double confidence) const {
  if (through_origin) return 0.0;
  return t_factor(confidence, static_cast<double>(dof)) * intercept_se;
}

double LineFit::at_se(double x) const {
  const double v =
      intercept_se * intercept_se + x * x * slope_se * slope_se + 2 * x * cov_slope_intercept;
  return std::sqrt(std::max(0.0, v));
}

namespace {

double r_squared(const Eigen::VectorXd& x, const Eigen::VectorXd& y, double a, double b) {
  const double mean = y.mean();
  double ssr = 0, sst = 0;
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    const double r = y[i] - (a + b * x[i]);
    ssr += r * r;
    sst += (y[i] - mean) * (y[i] - mean);
  }
  return sst > 0 ? 1.0 - ssr / sst : kNaN;
}

void check_sizes(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  if (x.size() != y.size()) throw std::invalid_argument("fit_line: x and y sizes differ");
}

}  // namespace

LineFit fit_line(const Eigen::VectorXd& x, const Eigen::VectorXd& y, bool through_origin) {
  gsl_init();
  check_sizes(x, y);
  LineFit f;
  f.n = static_cast<long>(x.size());
  f.through_origin = through_origin;
  f.dof = f.n - (through_origin ? 1 : 2);
  if (f.dof < 0 || f.n < 1) return f;
  const auto n = static_cast<std::size_t>(f.n);
  double sumsq = 0;
  if (through_origin) {
    double c1 = 0, cov11 = 0;
    gsl_fit_mul(x.data(), 1, y.data(), 1, n, &c1, &cov11, &sumsq);
    f.slope = c1;
    f.slope_se = f.dof > 0 ? std::sqrt(cov11) : kNaN;
  } else {
    double c0 = 0, c1 = 0, cov00 = 0, cov01 = 0, cov11 = 0;
    gsl_fit_linear(x.data(), 1, y.data(), 1, n, &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
    f.intercept = c0;
    f.slope = c1;
    f.slope_se = f.dof > 0 ? std::sqrt(cov11) : kNaN;
    f.intercept_se = f.dof > 0 ? std::sqrt(cov00) : kNaN;
    f.cov_slope_intercept = f.dof > 0 ? cov01 : kNaN;
  }
  f.residual_sd = f.dof > 0 ? std::sqrt(sumsq / static_cast<double>(f.dof)) : kNaN;
  f.r2 = r_squared(x, y, f.intercept, f.slope);
  return f;
}

LineFit fit_line_weighted(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                          const Eigen::VectorXd& sigma) {
  gsl_init();
  check_sizes(x, y);
  if (sigma.size() != x.size()) throw std::invalid_argument("fit_line_weighted: sigma size");
  LineFit f;
  f.n = static_cast<long>(x.size());
  f.weighted = true;
  f.dof = f.n - 2;
  if (f.n < 2) return f;
  const Eigen::VectorXd w = sigma.array().square().inverse();
  double c0 = 0, c1 = 0, cov00 = 0, cov01 = 0, cov11 = 0, chisq = 0;
  gsl_fit_wlinear(x.data(), 1, w.data(), 1, y.data(), 1, static_cast<std::size_t>(f.n), &c0, &c1,
                  &cov00, &cov01, &cov11, &chisq);
  f.intercept = c0;
  f.slope = c1;
  f.chi2_dof = f.dof > 0 ? chisq / static_cast<double>(f.dof) : kNaN;
  const double scale = f.dof > 0 ? std::max(1.0, f.chi2_dof) : 1.0;
  f.slope_se = std::sqrt(cov11 * scale);
  f.intercept_se = std::sqrt(cov00 * scale);
  f.cov_slope_intercept = cov01 * scale;
  f.r2 = r_squared(x, y, c0, c1);
  return f;
}

}  // namespace drillsim::labtest
