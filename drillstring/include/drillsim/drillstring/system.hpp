#pragma once
// The coupled torsional–axial drill-string ODE y' = f(t, y) for CVODE / odeint.
//
// Coordinates are taken relative to steady drilling so that error control acts on the
// vibrations, not on the ever-growing rotation angle: θ_i = φ_i − Ω_ref t (twist w.r.t. the
// reference rotation) and u_i = x_i − V_ref t (axial displacement w.r.t. the steady descent).
// Equations of motion (free DOFs):
//   M_t θ̈ + C_t θ̇ + K_t θ = − c_t ℓ (θ̇ + Ω_ref) − e_0 (k_p θ̇_0 + k_i θ_0) − e_N TOB
//   M_a ü + C_a u̇ + K_a u = w − c_a ℓ (u̇ + V_ref) − e_0 F_hook − e_N WOB
// The PI top-drive torque k_p(Ω_ref − φ̇_0) + k_i∫(Ω_ref − φ̇_0)dt equals −k_p θ̇_0 − k_i θ_0,
// so the controller needs no extra state. C_t, C_a are modal damping matrices (rigid modes
// undamped); c_t, c_a the distributed viscous (mud) damping per metre; w the buoyed weights.
//
// Depth of cut per revolution d:
//  - constant WOB: d solves WOB(Ω_bit, d) = WOB_set (no axial DOFs);
//  - quasi-static: d = 2π V_bit / Ω_s with Ω_s = max(Ω_bit, Ω_min) smoothed;
//  - regenerative (Richard, Germay & Detournay 2007, J. Sound Vib. 305): d = N[U(t) − U(t − t_N)]
//    written as the transport of the rock-surface height s(θ, t) behind a blade,
//    ∂s/∂t + Ω⁺ ∂s/∂θ = 0 on θ ∈ [0, 2π/N], s(0, t) = s_M + r(U − s_M) ≈ max(U, s_M) with
//    s_M = s(2π/N, t) and r = smooth_ramp of width doc_smoothing_m, discretised by second-order
//    upwind differences (method of lines). The bit law receives the signed d = N(U − s_M) (it
//    carries no load for d ≤ 0, see BitRockLaw::evaluate); doc() is the clipped max(d, 0),
//    doc_signed() the signed value (negative: the bit is off the surface the last blade left).
//    Steady drilling: each blade removes h = 2πV/(NΩ) = r(U − s_M), so d = N r⁻¹(h), which is
//    2πV/Ω less N w²/(4h) (w the smoothing width).
#include "drillsim/drillstring/bit_rock.hpp"
#include "drillsim/drillstring/ode.hpp"
#include "drillsim/drillstring/string_model.hpp"

#include <memory>

namespace drillsim::ds {

enum class DocModel { QuasiStatic, Regenerative };
enum class DampingModel { Modal, Rayleigh };
/// Dense: n×n damping matrices, every mode (the reference). Sparse: tridiagonal K, M, modal
/// damping as LowRankDamping, a sparse Jacobian for CVODE's band solver and shift-invert
/// eigen solves (docs/STRING_NUMERICS.md, large strings). Auto: Sparse above
/// kDenseModesMaxDofs free torsional DOFs with lumped mass, else Dense.
enum class MatrixPath { Auto, Dense, Sparse };

struct ModelOptions {
  DocModel doc = DocModel::QuasiStatic;
  DampingModel damping = DampingModel::Modal;
  /// Rayleigh: ratios given at these two frequencies [Hz] (first ratio of each list is used).
  double rayleigh_f1_Hz = 1.0, rayleigh_f2_Hz = 200.0;
  /// Regenerative: cells over one blade interval 2π/N (>= 4); delay_resolution() gives the
  /// count that resolves a frequency at a speed (docs/STRING_NUMERICS.md).
  int delay_cells = 100;
  double doc_smoothing_m = 1e-6;   ///< smooth max() in the regenerative surface update
  double omega_min_rad_s = 0.5;    ///< quasi-static d: floor of Ω in 2πV/Ω
  bool event_stick = false;        ///< event-driven stick (constant WOB only)
  MatrixPath matrices = MatrixPath::Auto;
  /// Sparse path: modes whose modal damping is exact (LowRankDamping); the modes above get the
  /// stiffness-proportional residual. Also the torsional modes the stability analysis uses.
  int damping_modes = 200;
};

/// Steady drilling at the reference speed and axial setting.
struct OperatingPoint {
  double omega_rad_s = 0, rop_m_s = 0, wob_N = 0, tob_N_m = 0, doc_m = 0;
  double dT_domega_at_wob = 0;  ///< slope of T(Ω) at constant WOB [N·m·s/rad]
  double hook_load_N = 0;       ///< HookLoad mode
  double top_torque_N_m = 0;    ///< motor torque in steady state
};

class DrillStringSystem : public OdeSystem {
 public:
  DrillStringSystem(const StringParams& p, std::shared_ptr<const BitRockLaw> law,
                    const ModelOptions& opt);

  // OdeSystem
  int size() const override { return n_; }
  void rhs(double t, const double* y, double* ydot) const override;
  bool jacobian(double t, const double* y, Eigen::MatrixXd& J) const override;
  /// A Newton matrix for the band solver as entries, without an n×n matrix: on the sparse path
  /// without the low-rank part of the modal damping (weak, ~2ζω), on the dense path with the
  /// dense damping's entries next to the diagonal only (those inside the band: the same matrix
  /// the band solver took from jacobian()). False when the Jacobian is not banded.
  bool sparse_jacobian(double t, const double* y, std::vector<Eigen::Triplet<double>>& J) const override;
  std::pair<int, int> bandwidth() const override;
  /// Lumped mass without the regenerative delay: every state entry is an (angle, rate) or
  /// (displacement, velocity) pair of a node (LinearSolver::Schur).
  bool velocity_pairs() const override { return bandwidth().first >= 0; }
  int num_events() const override { return opt_.event_stick ? 1 : 0; }
  void events(double t, const double* y, double* g) const override;

  // Layout
  int nodes() const { return fe_.nodes(); }
  bool has_axial() const { return p_.axial.mode != AxialMode::ConstantWob; }
  int theta_index(int node) const { return tidx_[node]; }  ///< −1 when prescribed; θ̇ at +1
  int axial_index(int node) const { return aidx_[node]; }  ///< −1 when absent; u̇ at +1
  int delay_index(int cell) const { return didx0_ + (opt_.delay_cells - 1 - cell); }
  int delay_cells() const { return opt_.doc == DocModel::Regenerative ? opt_.delay_cells : 0; }

  // Physical quantities from a state
  double node_omega(const double* y, int node) const;  ///< φ̇ [rad/s]
  double node_axial_velocity(const double* y, int node) const;  ///< ẋ [m/s]
  /// Depth of cut per revolution that loads the bit [m], clipped at 0 (off bottom).
  double doc(const double* y) const;
  /// The signed depth the bit law receives [m]: regenerative N(U − s_M), negative while the bit
  /// is above the surface left by the previous blade; quasi-static 2πV/Ω_s.
  double doc_signed(const double* y) const;
  BitLoad bit_load(const double* y) const;           ///< TOB, WOB (ConstantWob: WOB_set)
  /// Torque the string exerts on the bit (elastic + damping), excluding the bit law.
  double string_torque_on_bit(const double* y) const;
  double top_torque(const double* y) const;          ///< motor torque (PI) [N·m]

  const OperatingPoint& operating_point() const { return op_; }
  /// Move the operating point (reference speed and axial set value) without rebuilding the
  /// discretisation or the damping: stability maps call this per grid point.
  void set_operating_point(double rpm, double wob_N, double top_velocity_m_s);
  /// A state at which the Jacobian equals the linearisation about steady drilling (the
  /// Jacobian depends on the state only through velocities, d and the surface profile).
  Eigen::VectorXd linearisation_state() const;
  /// Bit-load sensitivities at state y: entries (column, ∂TOB/∂y_col, ∂WOB/∂y_col).
  struct BitSensitivity { int column; double dT, dW; };
  std::vector<BitSensitivity> bit_sensitivity(const double* y) const;
  /// Jacobian with the bit-load derivative terms left out (they enter through the rows
  /// acc += −M⁻¹ e_N ∂TOB, ∂WOB); jacobian() = this + those terms.
  void jacobian_without_bit(const double* y, Eigen::MatrixXd& J) const;
  /// Acceleration-row response to a unit bit torque / unit WOB: column vectors (n).
  Eigen::VectorXd unit_bit_torque_response() const;
  Eigen::VectorXd unit_wob_response() const;
  /// State of steady drilling at the operating point (all θ̇ = u̇ = 0, static twist/stretch).
  Eigen::VectorXd steady_state() const;
  /// Mechanical energy ½θ̇ᵀMθ̇ + ½θᵀKθ (+ axial) of a state [J] (PI spring included).
  double mechanical_energy(const double* y) const;

  // Event-driven stick
  bool stuck() const { return stuck_; }
  /// Torque the rock exerts on the bit [N·m]: the law while sliding, the holding reaction
  /// (= string torque on the bit) while stuck.
  double rock_torque(const double* y) const { return stuck_ ? string_torque_on_bit(y) : bit_load(y).tob_N_m; }
  void set_stuck(bool s) const { stuck_ = s; }
  /// Sliding direction (±1) between stick events; the bit law keeps this torque sign until the
  /// next root of Ω_bit (see BitRockLaw::evaluate_sliding). Unused with regularised friction.
  int sliding_direction() const { return slide_dir_; }
  void set_sliding_direction(int d) const { slide_dir_ = d >= 0 ? 1 : -1; }

  const StringFE& fe() const { return fe_; }
  const StringParams& params() const { return p_; }
  const ModelOptions& options() const { return opt_; }
  const BitRockLaw& law() const { return *law_; }
  /// Dense path: the damping on the free torsional DOFs (sparse path: LowRankDamping::dense()).
  Eigen::MatrixXd torsion_damping() const { return lr_damping() ? Ct_lr_.dense() : Ct_; }
  bool sparse() const { return sparse_; }
  /// Damping held as LowRankDamping: the sparse path, and Rayleigh damping (tridiagonal) on
  /// either path; else the dense modal matrices.
  bool lr_damping() const { return sparse_ || opt_.damping == DampingModel::Rayleigh; }
  /// The damping of each bar in low-rank form (when lr_damping()).
  const LowRankDamping& torsion_damping_low_rank() const { return Ct_lr_; }
  const LowRankDamping& axial_damping_low_rank() const { return Ca_lr_; }
  /// y = C_t x on the free torsional DOFs (either path).
  void apply_torsion_damping(const Eigen::VectorXd& x, Eigen::VectorXd& y) const;
  /// Lumped inverse masses of the free DOFs (empty with consistent mass).
  const Eigen::VectorXd& torsion_inverse_mass() const { return Mt_diag_inv_; }
  const Eigen::VectorXd& axial_inverse_mass() const { return Ma_diag_inv_; }
  /// Free-DOF matrices (K, M) of the torsional bar incl. the PI spring on node 0.
  Eigen::SparseMatrix<double> torsion_K_free() const;
  Eigen::SparseMatrix<double> torsion_M_free() const;
  int torsion_first_free() const { return t0_; }

 private:
  void compute_operating_point();
  double regen_gap_for_removal(double h) const;  ///< r⁻¹(h): the gap U − s_M removing h
  void steady_surface(double U, double* y) const;  ///< steady surface cells behind bit at U
  void jacobian_impl(const double* y, Eigen::MatrixXd& J, bool with_bit) const;
  template <class Add>
  void jacobian_entries(const double* y, bool with_bit, bool low_rank, Add&& add) const;
  void build_layout();
  void build_damping();

  StringParams p_;
  std::shared_ptr<const BitRockLaw> law_;
  ModelOptions opt_;
  StringFE fe_;
  OperatingPoint op_;
  int n_ = 0, t0_ = 0, a0_ = 0, didx0_ = 0;
  std::vector<int> tidx_, aidx_;
  bool sparse_ = false;
  Eigen::MatrixXd Ct_, Ca_;        ///< dense path: damping on free DOFs (modal: dense)
  LowRankDamping Ct_lr_, Ca_lr_;   ///< sparse path
  Eigen::SparseMatrix<double> Kt_, Ka_;  ///< free-DOF stiffness blocks
  Eigen::VectorXd Mt_diag_inv_, Ma_diag_inv_;  ///< lumped
  Eigen::LDLT<Eigen::MatrixXd> Mt_ldlt_, Ma_ldlt_;  ///< consistent
  double omega_ref_ = 0, v_ref_ = 0;
  mutable bool stuck_ = false;
  mutable int slide_dir_ = 1;
  int law_direction() const { return opt_.event_stick ? slide_dir_ : 0; }
};

/// Resolution of the regenerative delay by the method of lines. A disturbance of frequency f
/// spans f·τ periods of the blade interval, τ = 2π/(NΩ) the delay between blades, so M cells
/// give M/(f·τ) cells per wavelength. The upwind scheme's phase and amplitude errors fall as
/// the square of the cell size: at 40 cells per wavelength the growth rate of a mode is within
/// a few per cent of the converged one (measured: docs/PERFORMANCE.md, tests).
struct DelayResolution {
  double delay_s = 0;               ///< τ at the slowest speed considered
  double frequency_Hz = 0;          ///< highest frequency of interest f
  double cells_per_wavelength = 0;  ///< M/(f·τ) with the cells in use
  int cells = 0;                    ///< cells in use
  int cells_needed = 0;             ///< ⌈c f τ⌉ for the requested c
  bool resolved = true;             ///< cells >= cells_needed
};
/// Delay between successive blades τ = 2π/(N Ω) [s]; +∞ when Ω ≤ 0.
double blade_delay_s(int blades, double omega_rad_s);
/// Cells that give cells_per_wavelength cells over a wavelength of frequency_Hz, at least 4.
int delay_cells_needed(double delay_s, double frequency_Hz, double cells_per_wavelength);
/// Frequency of the highest of the lowest `modes` torsional modes of the free string (incl.
/// the PI spring) [Hz]: the fastest mode string_stability reports.
double torsional_mode_frequency_Hz(const DrillStringSystem& sys, int modes);
/// The same from the string parameters alone (no bit law needed).
double torsional_mode_frequency_Hz(const StringParams& p, int modes);
/// Resolution with `cells` cells at the slowest speed rpm_min for frequency_Hz.
DelayResolution delay_resolution(int blades, double rpm_min, double frequency_Hz, int cells,
                                 double cells_per_wavelength);

}  // namespace drillsim::ds
