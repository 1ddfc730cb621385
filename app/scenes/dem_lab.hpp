#pragma once
// Evaluation of the DEM lab tests (pure functions, unit-tested): peak strength, Young's modulus
// (secant at 50 % of the peak, and tangent), Poisson-like ratio, the Mohr–Coulomb fit over
// several confining pressures, and the specimen width from its surface chain.
#include "drillsim/dem/dem.hpp"

#include <vector>

namespace drillsim::app {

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
double specimen_width(const dem::Particles& p, double probe_radius_m, double band = 0.25);

}  // namespace drillsim::app
