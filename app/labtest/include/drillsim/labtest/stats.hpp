#pragma once
// Statistics for the lab-test evaluation: normality of the noise (Jarque-Bera), the largest
// spectral peak against the noise floor, straight-line fits with standard errors and confidence
// intervals. Moments, least squares and the t / chi-square distributions are GSL's.
#include "drillsim/labtest/signal.hpp"

#include <Eigen/Dense>

#include <limits>

namespace drillsim::labtest {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Sample moments and the Jarque-Bera test: JB = n/6 (S^2 + K^2/4) with S the skewness and K
/// the excess kurtosis (population moments), asymptotically chi-square with 2 dof under
/// normality (Jarque & Bera 1980). p_value = P(chi2_2 >= JB).
struct Normality {
  long n = 0;
  double mean = kNaN, sd = kNaN;  ///< sd with n - 1
  double skewness = kNaN, excess_kurtosis = kNaN, jarque_bera = kNaN, p_value = kNaN;
};
Normality jarque_bera(const Eigen::VectorXd& x);

/// Largest spectral peak relative to the local noise floor (running median of the PSD over
/// `floor_bins` bins) among the bins at f >= f_min. A peak is a tone when its ratio exceeds both
/// the chance level for Gaussian noise (the largest of M bins exceeds it with probability alpha:
/// chi-square quantile at 1 - alpha / M with the Welch dof, over the chi-square median) and
/// min_dB (no flag for peaks too small to matter on long records).
struct Tone {
  int bins = 0;  ///< bins searched
  double peak_frequency_Hz = kNaN;
  double peak_to_floor_dB = kNaN;  ///< 10 log10(PSD / floor) at the peak
  double chance_dB = kNaN;         ///< the chance level above
  double threshold_dB = kNaN;      ///< max(chance_dB, min_dB)
  bool tone = false;
  Eigen::VectorXd floor;  ///< the floor for every PSD bin (NaN outside the search)
};
Tone spectral_peak(const Psd& p, double f_min_Hz, double alpha, double min_dB, int floor_bins = 31);

/// Straight-line least squares y = intercept + slope x (or y = slope x through the origin)
/// with GSL's gsl_fit_linear / gsl_fit_mul, unweighted: the standard errors come from the
/// scatter about the line (residual variance with dof = n - parameters).
/// Weighted (sigma given): gsl_fit_wlinear with w = 1/sigma^2; the covariance is scaled by the
/// Birge ratio chi2/dof when that exceeds 1 (scatter between points larger than their error
/// bars, e.g. sample-to-sample rock variability), never shrunk below the error bars.
struct LineFit {
  long n = 0, dof = 0;
  bool through_origin = false, weighted = false;
  double slope = kNaN, intercept = 0.0;
  double slope_se = kNaN, intercept_se = 0.0, cov_slope_intercept = 0.0;
  double residual_sd = kNaN;  ///< unweighted fits: sqrt(SSR / dof)
  double chi2_dof = kNaN;     ///< weighted fits: chi2 / dof
  double r2 = kNaN;           ///< 1 - SSR / SST (SST about the mean)
  /// Half-width of the two-sided confidence interval of the slope: t(dof) quantile * se;
  /// NaN without degrees of freedom.
  double slope_ci_half(double confidence) const;
  double intercept_ci_half(double confidence) const;
  /// Value of the line at x and its standard error (from the parameter covariance).
  double at(double x) const { return intercept + slope * x; }
  double at_se(double x) const;
};
LineFit fit_line(const Eigen::VectorXd& x, const Eigen::VectorXd& y, bool through_origin);
LineFit fit_line_weighted(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                          const Eigen::VectorXd& sigma);

/// Two-sided Student-t factor: the (1 + confidence)/2 quantile with dof degrees of freedom
/// (NaN for dof < 1).
double t_factor(double confidence, double dof);

}  // namespace drillsim::labtest
