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
//    ∂s/∂t + Ω⁺ ∂s/∂θ = 0 on θ ∈ [0, 2π/N], s(0, t) = max(U, s(2π/N, t)), d_n = max(U − s(2π/N), 0),
//    discretised by second-order upwind differences (method of lines).
#include "drillsim/drillstring/bit_rock.hpp"
#include "drillsim/drillstring/ode.hpp"
#include "drillsim/drillstring/string_model.hpp"

#include <memory>

namespace drillsim::ds {

enum class DocModel { QuasiStatic, Regenerative };
enum class DampingModel { Modal, Rayleigh };

struct ModelOptions {
  DocModel doc = DocModel::QuasiStatic;
  DampingModel damping = DampingModel::Modal;
  /// Rayleigh: ratios given at these two frequencies [Hz] (first ratio of each list is used).
  double rayleigh_f1_Hz = 1.0, rayleigh_f2_Hz = 200.0;
  int delay_cells = 100;           ///< regenerative: cells over one blade interval 2π/N
  double doc_smoothing_m = 1e-6;   ///< smooth max() in the regenerative surface update
  double omega_min_rad_s = 0.5;    ///< quasi-static d: floor of Ω in 2πV/Ω
  bool event_stick = false;        ///< event-driven stick (constant WOB only)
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
  std::pair<int, int> bandwidth() const override;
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
  double doc(const double* y) const;                 ///< depth of cut per revolution [m]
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
  const Eigen::MatrixXd& torsion_damping() const { return Ct_; }  ///< on free torsional DOFs
  /// Free-DOF matrices (K, M) of the torsional bar incl. the PI spring on node 0.
  Eigen::MatrixXd torsion_K_free() const;
  Eigen::MatrixXd torsion_M_free() const;
  int torsion_first_free() const { return t0_; }

 private:
  void compute_operating_point();
  void jacobian_impl(const double* y, Eigen::MatrixXd& J, bool with_bit) const;
  void build_layout();
  void build_damping();

  StringParams p_;
  std::shared_ptr<const BitRockLaw> law_;
  ModelOptions opt_;
  StringFE fe_;
  OperatingPoint op_;
  int n_ = 0, t0_ = 0, a0_ = 0, didx0_ = 0;
  std::vector<int> tidx_, aidx_;
  Eigen::MatrixXd Ct_, Ca_;        ///< damping on free DOFs (dense: modal)
  Eigen::VectorXd Mt_diag_inv_, Ma_diag_inv_;  ///< lumped
  Eigen::LDLT<Eigen::MatrixXd> Mt_ldlt_, Ma_ldlt_;  ///< consistent
  double omega_ref_ = 0, v_ref_ = 0;
  mutable bool stuck_ = false;
  mutable int slide_dir_ = 1;
  int law_direction() const { return opt_.event_stick ? slide_dir_ : 0; }
};

}  // namespace drillsim::ds
