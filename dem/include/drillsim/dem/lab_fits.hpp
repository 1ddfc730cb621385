#pragma once
// Evaluation of the DEM lab tests and of cut series (pure functions, unit-tested in
// tests/dem/test_lab_fits.cpp): peak strength, Young's modulus (secant at 50 % of the peak, and
// tangent), Poisson-like ratio, the Mohr–Coulomb fit over several confining pressures, the
// specimen width from its surface chain, and the weighted trend of cutting means against the
// rate (seed §4: forces vs RPM).
#include "drillsim/dem/particles.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace drillsim::dem {

/// Stress–strain metrics of one test. Strains compression positive from the start of the
/// deviatoric loading; q = σ1 − σ3.
struct CurveMetrics {
  bool valid = false;         ///< a peak with a pre-peak curve of at least 3 points
  std::size_t peak_index = 0;
  double peak_q_Pa = 0.0, peak_strain = 0.0;
  double secant_modulus_Pa = 0.0;  ///< E50 = 0.5 q_peak / ε(0.5 q_peak) (first crossing, interpolated)
  double tangent_modulus_Pa = 0.0; ///< least-squares slope dq/dε over pre-peak points with q in [lo, hi]·q_peak
  double poisson_ratio = 0.0;      ///< −dε_lat/dε_ax over the same points
  std::size_t window_points = 0;
};
inline constexpr double kTangentLo = 0.3, kTangentHi = 0.7;

CurveMetrics curve_metrics(const std::vector<double>& axial_strain, const std::vector<double>& q_Pa,
                           const std::vector<double>& lateral_strain);

/// Least-squares slope of y on x (NaN for fewer than 2 points or no spread in x).
double ls_slope(const std::vector<double>& x, const std::vector<double>& y);

/// σ1 = a + b σ3 (least squares over the peaks) with b = (1 + sin φ)/(1 − sin φ),
/// a = 2c √b (Jaeger, Cook & Zimmerman, Fundamentals of Rock Mechanics, §4.6).
struct MohrCoulombFit {
  bool valid = false;  ///< ≥ 2 distinct σ3 and b > 1
  double intercept_Pa = 0.0, slope = 0.0;
  double cohesion_Pa = 0.0, friction_angle_deg = 0.0;
  double residual_rms_Pa = 0.0;  ///< RMS of σ1 − (a + b σ3); 0 for two points
  std::size_t points = 0;
};
MohrCoulombFit fit_mohr_coulomb(const std::vector<double>& sigma3_Pa, const std::vector<double>& sigma1_Pa);

/// Width of the specimen between its left and right surface chains in the central band
/// |y − y_mid| < band·height: mean(x + r) of the right-side chain particles minus mean(x − r)
/// of the left-side ones (the largest chain; the particle extremes in the band when no chain
/// is found). y_mid and height are those of the particles' bounding box.
double specimen_width(const Particles& p, double probe_radius_m, double band = 0.25);

/// Weighted least-squares line y = a + b x through (x_i, y_i ± s_i) (Bevington & Robinson,
/// Data Reduction and Error Analysis, §6.4): slope b with standard error 1/sqrt(S_xx), scaled by
/// sqrt(χ²/(n−2)) when that exceeds 1 (scatter beyond the stated errors); the relative change
/// between the values at the lowest and highest x with its first-order error; the verdict
/// "rises" / "falls" when |b / SE| > z_min, else "no trend" (z_min is a normal quantile; with
/// the χ²-scaled SE, b / SE follows Student's t with n − 2 degrees of freedom, so for few
/// points |z| > 2 happens by chance more often than 5 %: 12 % for six points that scatter
/// beyond their errors). NaN and "n/a" for fewer than two
/// points, a non-positive or NaN error, or no spread in x.
struct Trend {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double slope = kNaN, slope_se = kNaN, chi2_dof = kNaN;
  double first = kNaN, first_se = kNaN, last = kNaN, last_se = kNaN;  ///< values at the lowest/highest x
  double rel_change = kNaN, rel_change_se = kNaN;                      ///< (last − first)/first
  double z = kNaN;                                                     ///< slope / slope_se
  std::string verdict = "n/a";
};
Trend fit_trend(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& s, double z_min);

/// Mean of replicate estimates x_i ± se_i (the same quantity on n specimens) with the larger of
/// two standard errors: the window errors' sqrt(Σ se_i²)/n and (n ≥ 2) the replicate spread's
/// s/sqrt(n), s the sample standard deviation (one specimen's errors understate the
/// specimen-to-specimen scatter). NaN mean and se for no estimates;
/// spread_se NaN for fewer than two.
struct ReplicateMean {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double mean = kNaN, se = kNaN, spread_se = kNaN;
};
ReplicateMean replicate_mean(const std::vector<double>& x, const std::vector<double>& se);

}  // namespace drillsim::dem
