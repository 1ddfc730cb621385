#pragma once
// Statistics over an operating window (a WOB x RPM grid, rows WOB, columns RPM): trapezoidal
// area weights, the stable area, empirical quantiles, the share of a quantity's variance from
// each force-map node, the error of stability-boundary speeds, and the stable area and torque slope of several bits under joint draws
// of their force maps' errors (docs/COUPLING.md §9).
#include "drillsim/coupling/uncertainty.hpp"

#include <Eigen/Dense>

#include <cstdint>
#include <string>
#include <vector>

namespace drillsim::coupling {

/// Trapezoidal weights of the grid nodes (wob x rpm) [rpm N]: Σ w_ij f_ij ≈ ∫∫ f dΩ dW.
Eigen::MatrixXd area_weights(const Eigen::VectorXd& rpm, const Eigen::VectorXd& wob);

/// Area of {G < 0} over the window by the trapezoidal weights [rpm N] (NaN nodes: not stable).
double stable_area(const Eigen::MatrixXd& G, const Eigen::VectorXd& rpm, const Eigen::VectorXd& wob);

/// Empirical q-quantile of v, linear between order statistics (Hyndman & Fan 1996, type 7);
/// NaN for an empty v.
double quantile(std::vector<double> v, double q);

/// Share of var(q) = variance(s, rho) from each map node k alone (its own Ft, Fn and their
/// correlation); all 0 when the variance is 0. The shares sum to 1.
std::vector<double> variance_shares(const Sensitivity& s, const std::vector<double>& rho);

/// Distance of stability-boundary speeds from reference ones (per WOB value, the speeds where
/// the growth rate changes sign along RPM, ascending): the largest and the mean |difference|
/// over the WOB values with as many crossings in both [rpm]. max_rpm is +inf when some WOB
/// value has a different number of crossings (matched false); mean_rpm 0 without any.
struct BoundaryError {
  double max_rpm = 0.0, mean_rpm = 0.0;
  bool matched = true;
};
BoundaryError boundary_error(const std::vector<std::vector<double>>& crossings,
                             const std::vector<std::vector<double>>& reference);

/// One bit's window for the comparison under errors.
struct WindowUnderErrors {
  std::string map_key;                    ///< bits with the same key share their map's draws
  const ForceMapData* data = nullptr;     ///< the map with its errors; null: no errors (nominal)
  Eigen::MatrixXd growth;                 ///< max Re(λ) per window node (wob x rpm)
  Eigen::MatrixXd p_unstable;             ///< the node's p_unstable (used where critical_shift is NaN)
  Eigen::MatrixXd critical_shift;         ///< slope shift at or below which the node is unstable (NaN: none single)
  std::vector<Sensitivity> sensitivities; ///< linear slope sensitivities per node, k = i n_rpm + j
  Sensitivity point_sensitivity;          ///< of the slope at the common point
  double point_slope = 0.0;               ///< nominal slope at the common point [N m s/rad]
};

/// Per draw r of the map errors (one realisation per distinct map_key, seeded by
/// fnv1a64(map_key) + seed · 1000003 + r, shared by the bits on that map, independent between
/// maps): each bit's stable area and common-point slope, the slopes moved linearly by the
/// draw's normalised errors and each node stable unless its slope shift is at or below its
/// critical shift.
struct WindowDraws {
  std::vector<std::vector<double>> stable_area;  ///< [bit][draw] [rpm N]
  std::vector<std::vector<double>> point_slope;  ///< [bit][draw] [N m s/rad]
};
WindowDraws window_draws(const std::vector<WindowUnderErrors>& bits, const Eigen::MatrixXd& weights, int draws,
                         std::uint64_t seed);

}  // namespace drillsim::coupling
