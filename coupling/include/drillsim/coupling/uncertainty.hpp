#pragma once
// Errors of a map-based bit law: the force map's standard errors carried to an operating point
// (TOB, depth of cut, WOB and the torque slope), map realisations for the Monte Carlo that
// checks the linearisation, and the probability that a point is unstable given the slope's
// error. The error model and its verification: docs/COUPLING.md ("Errors through the chain").
//
// Error model: the values at map node k have errors with standard deviations SE(Ft)_k, SE(Fn)_k
// and correlation ρ_k (ForceMapData::ft_fn_corr; 0 when the map has none); nodes are
// independent of each other (each is its own cut). An operating-point quantity q (at constant
// WOB: the depth d solving W(Ω, d) = W*, then T(Ω, d) and dT/dΩ|_W; at constant ROP: W and T
// at d = 2πV/Ω) is a smooth function of the node values, so to first order
//   Var q = Σ_k a_t,k² + a_n,k² + 2 ρ_k a_t,k a_n,k,     a_·,k = SE_·,k ∂q/∂F_·,k,
// with a_·,k from central differences of the solved point under node shifts ±h·SE_·,k
// (exact for the Hermite map with finite-difference slopes, which is linear in its node values,
// up to the curvature of the depth solve; for monotone slopes the map is piecewise linear in
// them and the differences give the local gradient).
#include "drillsim/coupling/map_bit_law.hpp"
#include "drillsim/coupling/operating_point.hpp"
#include "drillsim/drillstring/stability.hpp"

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

namespace drillsim::coupling {

/// a_t,k and a_n,k of one quantity (in the quantity's unit), one entry per map node.
struct Sensitivity {
  std::vector<double> ft, fn;
};

/// Σ_k a_t,k b_t,k + a_n,k b_n,k + ρ_k (a_t,k b_n,k + a_n,k b_t,k): the covariance of two
/// quantities of the same map (rho empty = 0). Quantities of different maps are independent.
double covariance(const Sensitivity& a, const Sensitivity& b, const std::vector<double>& rho);
double variance(const Sensitivity& a, const std::vector<double>& rho);

/// One operating point with the standard errors of its quantities.
struct PointErrors {
  OperatingPoint point;            ///< the nominal point (as solve_at_wob / at_rop)
  double tob_se_N_m = 0;           ///< TOB
  double slope_se = 0;             ///< dTOB/dΩ along the curve [N·m·s/rad]
  double doc_se_m = 0;             ///< depth per revolution (constant WOB; 0 at constant ROP)
  double wob_se_N = 0;             ///< WOB (constant ROP; 0 at constant WOB)
  Sensitivity tob, slope, doc, wob;
};

class MapLawErrors {
 public:
  /// The law's force model must be a ForceMap (std::invalid_argument otherwise). step_se is
  /// the node shift h in units of the node's SE.
  explicit MapLawErrors(const MapBitLaw& law, double step_se = 1e-2);
  bool has_errors() const { return !pert_.empty(); }
  std::size_t nodes() const { return nodes_; }
  const std::vector<double>& correlation() const { return rho_; }
  /// Constant WOB (OperatingPointError when a shifted map cannot reach the WOB).
  PointErrors at_wob(double omega_rad_s, double wob_N) const;
  /// Constant ROP.
  PointErrors at_rop(double omega_rad_s, double rop_m_s) const;
  const MapBitLaw& law() const { return *nominal_; }

 private:
  template <class Solve>
  PointErrors evaluate(const Solve& solve, bool at_wob) const;
  struct Shifted {
    std::size_t node;
    bool fn;            ///< field: Fn (true) or Ft
    double se;          ///< the node's SE of that field
    std::shared_ptr<MapBitLaw> plus, minus;
  };
  std::shared_ptr<const MapBitLaw> nominal_;
  std::vector<Shifted> pert_;
  std::vector<double> rho_;
  std::size_t nodes_ = 0;
  double h_ = 1e-2;
};

/// One realisation of the map's values: every node's (Ft, Fn) drawn from the normal law of its
/// errors (mean the map's value, SE and correlation as stored), the SEs kept. Deterministic in
/// seed (std::mt19937_64 and the Box–Muller transform, the same on every platform).
ForceMapData map_realisation(const ForceMapData& m, std::uint64_t seed);

/// The map law rebuilt on other data (the same bit, options and map options).
std::shared_ptr<MapBitLaw> law_on(const MapBitLaw& law, ForceMapData data);

/// Replicates (or times the cut length) each map point needs for a target SE of a quantity
/// whose SE is se today: errors of steady cuts fall as 1/√(length · replicates) beyond the
/// force correlation length (docs/STEADY_CUTTING.md). ≥ 1; +inf when target ≤ 0.
double replicates_for(double se, double target_se);

// ---------------------------------------------------------------------------------------------
// Probability of instability

/// The bit law with its speed derivative shifted: evaluate() returns ∂TOB/∂Ω + δ (TOB and the
/// other derivatives unchanged). For the linear stability analysis only (it is not the
/// derivative of the torque it returns): the state matrix then sees the slope at constant
/// WOB or ROP moved by exactly δ. The shift is set by the owner between analyses.
class SlopeShiftLaw : public ds::BitRockLaw {
 public:
  explicit SlopeShiftLaw(std::shared_ptr<const ds::BitRockLaw> base);
  void set_shift(double delta_N_m_s) { delta_ = delta_N_m_s; }
  double shift() const { return delta_; }
  ds::BitLoad evaluate(double omega_rad_s, double doc_m) const override;
  double static_torque_N_m(double doc_m) const override { return base_->static_torque_N_m(doc_m); }
  double doc_for_wob(double omega_rad_s, double wob_N) const override { return base_->doc_for_wob(omega_rad_s, wob_N); }
  std::string name() const override { return base_->name(); }
  const ds::BitRockLaw& base() const { return *base_; }

 private:
  std::shared_ptr<const ds::BitRockLaw> base_;
  double delta_ = 0;
};

struct InstabilityProbability {
  double p_unstable = 0;      ///< P(max Re λ ≥ 0) for a slope error ~ N(0, σ²)
  double critical_shift = 0;  ///< δ* where the growth rate crosses 0 (±inf: no crossing within ±z_max σ)
  int evaluations = 0;        ///< growth-rate evaluations spent (besides the nominal one)
  bool monotone = true;       ///< false: the signs at −z σ, 0, +z σ do not fit one crossing; p by quadrature
};

struct InstabilityOptions {
  double z_max = 5.0;        ///< search ±z_max σ (p below Φ(−5) = 2.9e-7 is reported as 0)
  double tol_sigma = 1e-3;   ///< crossing located to this fraction of σ
  int quadrature = 64;       ///< equal-probability slope quantiles of the fallback
  /// A guess of δ* (e.g. the critical slope of a neighbouring point, which is the same wherever
  /// the state matrix depends on the operating point only through the slope): accepted when
  /// g(hint − ε) ≥ 0 > g(hint + ε), ε = tol_sigma σ (two evaluations); NaN: none.
  double hint = std::numeric_limits<double>::quiet_NaN();
};

/// p = P(g(δ) ≥ 0), δ ~ N(0, σ²), with g(δ) the maximum growth rate [1/s] when the slope is
/// shifted by δ and g0 = g(0). A falling torque characteristic acts as negative damping at the
/// bit, so the unstable shifts are δ ≤ δ*: p = Φ(δ*/σ) at the root δ* of g (bracketed, Illinois
/// regula falsi). The signs of g at −z_max σ, 0 and +z_max σ are checked for that pattern (g
/// itself need not be monotone on the stable side); where it fails, p is the share of
/// `quadrature` equal-probability quantiles at which g ≥ 0.
InstabilityProbability instability_probability(const std::function<double(double)>& g, double g0, double sigma,
                                               const InstabilityOptions& opt = {});

/// Standard normal distribution function.
double normal_cdf(double z);

// ---------------------------------------------------------------------------------------------
// Slope errors of a map law at constant WOB, for the string scenes

/// Linear: the slope ~ N(ŝ, SE²) with the linearised SE (MapLawErrors). Sampled: the slopes of
/// `samples` map realisations (seeds seed+1 …), for errors too large for the linearisation
/// (the slope's SE beyond ~15 % of the slope, docs/COUPLING.md).
struct SlopeErrorOptions {
  bool sampled = false;
  int samples = 400;
  std::uint64_t seed = 1;
};

class SlopeErrors {
 public:
  SlopeErrors(const MapBitLaw& law, const SlopeErrorOptions& opt);
  struct AtPoint {
    OperatingPoint point;
    double slope_se = 0, tob_se_N_m = 0, doc_se_m = 0;
    MapCoverage coverage;
    std::vector<double> shifts;  ///< sampled: s_r − ŝ of the realisations that reach the WOB
    int out_of_reach = 0;        ///< sampled: realisations that cannot carry the WOB
  };
  AtPoint at_wob(double omega_rad_s, double wob_N) const;
  /// P(unstable) with g(δ) the growth rate at slope ŝ + δ and g0 = g(0): instability_probability
  /// on the linear σ, or on the samples' sd with p the share of samples beyond the crossing
  /// (non-monotone g: g at every sample).
  InstabilityProbability probability(const AtPoint& a, const std::function<double(double)>& g, double g0,
                                     const InstabilityOptions& opt = {}) const;
  bool has_errors() const { return lin_.has_errors(); }
  const SlopeErrorOptions& options() const { return opt_; }

 private:
  MapLawErrors lin_;
  SlopeErrorOptions opt_;
  std::vector<std::shared_ptr<MapBitLaw>> real_;
};

/// A stability-map point's verdict with the map's errors: the slope's SE and the probability that
/// the point is unstable, the growth rate evaluated by the analyzer (whose system holds `law`)
/// at shifted slopes (docs/COUPLING.md §9). Without errors (E null) p is the nominal verdict
/// (0 or 1) and critical_shift is ±inf.
struct PointVerdict {
  double slope_se = 0, tob_se = 0, p_unstable = 0, critical_slope = 0, critical_shift = 0, coverage = 0;
  int evaluations = 0;
  bool monotone = true;
};
/// g0: the growth rate at the point (slope shift 0); critical_slope_hint: a critical slope tried
/// first (another point's; NaN: none), which saves the root search where the state matrix
/// depends on the point only through the slope.
PointVerdict point_verdict(ds::StabilityAnalyzer& an, SlopeShiftLaw& law, const SlopeErrors* E, double rpm, double wob,
                           double slope, double g0, double critical_slope_hint = std::numeric_limits<double>::quiet_NaN());

}  // namespace drillsim::coupling
