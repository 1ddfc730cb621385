#pragma once
// Linear stability of steady drilling. The state matrix A = ∂f/∂y at the operating point
// carries the bit torque slope ∂TOB/∂Ω at the bit node and, with axial DOFs, the
// axial–torsional coupling through the depth of cut. Its eigenvalues give per-mode growth
// rates Re(λ); next to them the analytical criterion of Hohl et al. (J. Sound Vib. 342, 2015):
//   mode i is self-excited when  −(∂T/∂Ω) φ_{i,bit}² > 2 D_i ω_i   (φ mass-normalised),
// with first-order growth rate σ_i ≈ (−(∂T/∂Ω) φ_{i,bit}² − 2 D_i ω_i) / 2.
#include "drillsim/drillstring/system.hpp"

#include <Eigen/Dense>

#include <vector>

namespace drillsim::ds {

enum class StabilityMethod { Full, Modal };

struct StabilityOptions {
  /// Full: eigenvalues of the complete state matrix. Modal: Galerkin projection onto the
  /// lowest `modes` undamped modes of each bar (delay cells kept in full) — much faster,
  /// exact in the limit of all modes; its error is measured against Full in the tests/docs.
  StabilityMethod method = StabilityMethod::Full;
  int modes = 40;
  /// Rank-one update (torsional model at constant WOB): A = A_lin + u sᵀ(op) with A_lin (the
  /// string without the bit) fixed, u the response to a unit bit torque and s the bit-torque
  /// sensitivity. A_lin = VΛV⁻¹ is decomposed once; per operating point the eigenvalues are the
  /// roots of the secular equation 1 = Σ_k ρ_k/(λ − λ_k), found by deflated Newton from each
  /// pole (O(n²) instead of O(n³)). Every point is checked (roots distinct, backward error,
  /// Σλ = tr A); a point that fails is solved densely. Models with axial DOFs (rank-two
  /// coupling through the depth of cut) always use the dense solve.
  bool low_rank_update = true;
};

struct ModeStability {
  double frequency_Hz = 0;        ///< undamped torsional mode of the free string (incl. PI spring)
  double bit_amplitude = 0;       ///< φ_bit (mass-normalised) [1/√(kg·m²)]
  double damping_ratio = 0;       ///< D_i = φᵢᵀCφᵢ / (2ω_i)
  double hohl_excitation = 0;     ///< −(∂T/∂Ω) φ_bit² [1/s]
  double hohl_damping = 0;        ///< 2 D_i ω_i [1/s]
  bool hohl_unstable = false;
  double hohl_growth_rate = 0;    ///< first-order σ_i [1/s]
  double growth_rate = 0;         ///< Re λ of the matched eigenvalue [1/s]
  double eig_frequency_Hz = 0;    ///< Im λ / 2π of the matched eigenvalue
};

struct StabilityPoint {
  double rpm = 0, wob_N = 0, tob_N_m = 0, doc_m = 0;
  double torque_slope = 0;        ///< ∂TOB/∂Ω at constant WOB [N·m·s/rad]
  double max_growth_rate = 0;     ///< max Re λ over oscillatory eigenvalues [1/s]
  double max_growth_frequency_Hz = 0;
  bool stable = true;
  Eigen::VectorXcd eigenvalues;   ///< upper half plane (Im ≥ 0), sorted by frequency
  /// Lowest torsional modes: the count requested, or (report_modes <= 0) every mode up to and
  /// including the highest one that is unstable by its eigenvalue or by the Hohl criterion,
  /// at least kAutoReportModes.
  std::vector<ModeStability> modes;
  bool hohl_stable = true;        ///< no torsional mode Hohl-unstable (all modes, not only those reported)
  double hohl_max_growth_rate = 0;  ///< max first-order Hohl growth over all torsional modes [1/s]
};

/// Modes reported at least when StabilityAnalyzer's report_modes <= 0.
inline constexpr int kAutoReportModes = 20;

class StabilityAnalyzer {
 public:
  /// sys is copied; its operating point is moved per query. report_modes <= 0: every mode up
  /// to the highest unstable one (see StabilityPoint::modes).
  StabilityAnalyzer(const DrillStringSystem& sys, const StabilityOptions& opt, int report_modes);
  /// Frequencies of the free string's torsional modes [rad/s], ascending.
  const Eigen::VectorXd& torsional_omega() const { return w_t_; }
  /// Linearise at (rpm, wob) (TopVelocity mode: wob is ignored, the top velocity of the
  /// system is kept) and analyse.
  StabilityPoint at(double rpm, double wob_N);
  /// As at(), but the rank-one update starts each root from the previous call's roots
  /// (continuation along a line of neighbouring map points): a few Newton steps per root instead
  /// of the deflated search. Checked as at(); a point that fails the check is solved as by at()
  /// (and densely if that fails too). Without the rank-one update the same as at().
  StabilityPoint next(double rpm, double wob_N);
  /// Full state matrix at the current operating point.
  Eigen::MatrixXd state_matrix() const;
  const DrillStringSystem& system() const { return sys_; }
  /// Points solved by the low-rank update / by the dense fallback (after the check failed).
  long low_rank_points() const { return lr_points_; }
  long dense_fallbacks() const { return lr_fallbacks_; }
  /// next(): points solved by continuation / points whose continuation failed the check.
  long continuation_points() const { return lr_cont_points_; }
  long continuation_failures() const { return lr_cont_failures_; }
  /// Sparse path: shift-invert Arnoldi runs so far, and those that stopped at their largest
  /// Krylov space before all wanted eigenvalues converged (their trusted disc is smaller, the
  /// next shift closer: coverage is kept, only the shift count grows).
  long sparse_shifts() const { return sp_shifts_; }
  long sparse_unconverged() const { return sp_unconverged_; }
  /// Sparse path: eigenvalues are searched up to this |Im λ| [rad/s] (5 % above it).
  double sparse_band_rad_s() const { return sp_omega_top_; }

 private:
  Eigen::MatrixXd reduced_state_matrix() const;
  void setup_low_rank(const Eigen::MatrixXd& Alin, const Eigen::VectorXd& u, const Eigen::MatrixXd& R);
  bool low_rank_eigenvalues(Eigen::VectorXcd& ev, const Eigen::VectorXcd* warm, const Eigen::VectorXcd* warm2) const;
  StabilityPoint solve(double rpm, double wob_N, bool continuation);
  Eigen::VectorXcd lr_prev_, lr_prev2_;  ///< roots of the previous two rank-one points (by pole)
  double lr_prev_rpm_ = 0, lr_prev_wob_ = 0, lr_prev2_rpm_ = 0, lr_prev2_wob_ = 0;
  int lr_warm_valid_ = 0;                ///< how many of them are valid
  long lr_cont_points_ = 0, lr_cont_failures_ = 0;
  void setup_sparse();
  Eigen::VectorXcd sparse_eigenvalues();
  Eigen::MatrixXd sp_P_, sp_Q_;  ///< sparse path: low-rank damping of the state matrix, P Qᵀ
  double sp_omega_top_ = 0;
  long sp_shifts_ = 0, sp_unconverged_ = 0;
  DrillStringSystem sys_;
  StabilityOptions opt_;
  int report_modes_;
  // Torsional modes of the free string (for Hohl and matching).
  Eigen::VectorXd w_t_;
  Eigen::MatrixXd phi_t_;  ///< on free torsional DOFs
  Eigen::MatrixXd C_t_total_;
  Eigen::VectorXd hohl_damping_;  ///< φ_kᵀ C φ_k = 2 D_k ω_k per mode
  // Modal projection (method Modal): y ≈ R z, z = L y, A_r = L A R.
  Eigen::MatrixXd R_, L_, Alin_r_;
  Eigen::VectorXd uT_r_, uW_r_;
  // Rank-one update data: poles Λ of A_lin, R·V (full-state rows of its eigenvectors), V⁻¹u, R·u.
  bool lr_ = false;
  Eigen::VectorXcd lr_lambda_;
  Eigen::MatrixXcd lr_V_;
  Eigen::VectorXcd lr_Wu_;
  Eigen::VectorXd lr_Ru_;
  double lr_trace_lin_ = 0;
  double lr_scale_ = 1;       ///< max |λ_k|
  long lr_points_ = 0, lr_fallbacks_ = 0;
};

}  // namespace drillsim::ds
