#pragma once
// Cutter kinematics and the rate models of the cutting scene (seed §3.1, §3.4, §4.2).
//  - Tangential speed: constant, from RPM and the track radius (v = 2π r n/60) or given.
//  - Vertical: constant depth of cut (position prescribed exactly) or constant axial force
//    through a PID servo on the cutter's vertical position (seed §4.2: "a PID controller is
//    used to achieve the target force in the axial direction").
//  - Rate models driven by the macroscopic cutting speed (seed §3.4, Fig. 7): none; C, normal
//    bond strength linear in v (§3.4.1); D, yield overlap δ_p linear in v with δ_p(v_ref) = 2e-6 m
//    (§3.4.2). They act through Simulation::apply_rate, every step.
#include "drillsim/dem/laws.hpp"

#include <string>

namespace drillsim::dem {

/// Cutting (tangential) speed. speed_m_s > 0 is used directly; otherwise v = 2π r·rpm/60.
struct CuttingSpeed {
  double speed_m_s = 0.0;       ///< direct value [m/s]; 0 = from rpm and radius; ≥ 0
  double rpm = 60.0;            ///< rotary speed [rev/min]; > 0 when used
  /// Track radius [m]. The seed does not state it; 0.1 m puts 30/60/90 rpm at 0.31/0.63/0.94 m/s.
  double track_radius_m = 0.1;
  double value() const;         ///< [m/s]
  void validate(const std::string& prefix = "speed.") const;
  static CuttingSpeed direct(double v) { return {v, 60.0, 0.1}; }
  static CuttingSpeed from_rpm(double rpm, double radius_m = 0.1) { return {0.0, rpm, radius_m}; }
};

/// Rate-dependency strategy of seed §3.4: none, C (bond strengths linear in v), D (yield overlap
/// linear in v); case names "none", "C", "D" (rate_model_name, parse_rate_model).
enum class RateModel { None, BondStrength /* strategy C */, YieldOverlap /* strategy D */ };

/// Rate model of the cutting scene (and of the lab scenes at their stated speed). The slopes are not given in the seed (its Fig. 9/12 show
/// only the outcome); the defaults give σ_c and δ_p ±25 % / ±50 % at 30/90 rpm about 60 rpm on
/// the default 0.1 m track.
struct CuttingRateModel {
  using Kind = RateModel;
  Kind kind = Kind::None;
  double reference_speed_m_s = 0.2 * 3.14159265358979323846;  ///< v_ref (60 rpm at 0.1 m); > 0
  /// C: σ_c(v)/σ_c = 1 + c_σ (v − v_ref) for every bond's normal (tensile) strength [1/(m/s)].
  double bond_strength_slope_s_m = 0.8;
  /// D: δ_p(v) = δ_p,ref + c_δ (v − v_ref) for the elastoplastic particle contacts.
  double yield_overlap_ref_m = 2e-6;       ///< δ_p(v_ref) (seed §3.4.2: 2e-6 m); > 0
  double yield_overlap_slope_s = 3.2e-6;   ///< c_δ [m per m/s]
  void validate(const std::string& prefix = "rate.") const;
  /// Factors at speed v. Only the model's own parameter moves: None and D keep the bond scale
  /// at 1, None and C keep δ_p at base_yield_overlap_m (the contact model's value).
  /// Throws ParameterError when the linear law leaves its positive range at v.
  RateFactors factors(double speed_m_s, double base_yield_overlap_m) const;
  static const char* name(Kind k);
  /// The case-facing table (docs/DESIGN.md §7); yield_overlap_ref_m is the contact model's
  /// yield_overlap_m and not a field of its own.
  static const params::Descriptor<CuttingRateModel>& descriptor();
};

/// "none", "C", "D".
const std::string& rate_model_name(RateModel m);
/// The strategy a case name stands for; ParameterError naming the allowed names otherwise.
RateModel parse_rate_model(const std::string& name);

/// PID gains of the constant-force servo. With e = F_target − F̃n (F̃n the low-pass filtered
/// axial force per unit length, N/m) the cutter's vertical velocity is
///   v_y = −clamp(kp e + ki ∫e dt − kd dF̃n/dt, ±max_speed)
/// (more force needed → move down; derivative on the measurement, so a set-point step gives no
/// kick). Anti-windup: the integral is frozen while kp ē + ki∫e (ē the error low-passed over the
/// PI time constant kp/ki) is saturated in the direction ē pushes, and clamped so that ki∫e
/// alone never exceeds max_speed. Judging saturation on ē rather than e keeps the short
/// one-sided force spikes of chipping in ∫e, so the mean force holds the target.
///
/// Speed scaling: the gains hold at reference_speed_m_s; at speed v they become kp·s, ki·s²,
/// kd, filter_time/s, max_speed·s with s = v/v_ref. That is a PID in the travel x = v t
/// (dy/dx = −(Kp e + Ki ∫e dx + Kd de/dx)), so the servo's response per millimetre of cut is the
/// same at every RPM and does not confound the rate effect (seed §4.2, Fig. 14–16).
/// reference_speed_m_s = 0 uses the gains as given at every speed.
///
/// Defaults (tuned on the default rock, DOC ≈ 1.5–2.5 mm, 60 rpm; see the cutting report):
/// a PI designed on the quasi-static plant Fn ≈ DS·d with DS ≈ 3.4e8 Pa for ω = 1000 rad/s,
/// ζ = 0.8 (kp = 2ζω/DS, ki = ω²/DS). The indentation stiffness under the chamfer (≳1e10 N/m²)
/// makes the P loop much faster than that design (crossover kp·k ≈ 5e4 rad/s), so the filter
/// must stay well above it: 1 µs (a 50 µs filter gave a limit cycle in trials).
struct ServoGains {
  double kp = 4.7e-6;        ///< [m/s per N/m]
  double ki = 2.9e-3;        ///< [m/s² per N/m]
  double kd = 0.0;           ///< [m per N/m]
  double filter_time_s = 1e-6;  ///< first-order low-pass on Fn; ≥ 0 (0 = raw)
  double max_speed_m_s = 0.5;   ///< |v_y| limit; > 0
  double reference_speed_m_s = 0.2 * 3.14159265358979323846;  ///< 60 rpm at 0.1 m; 0 = no scaling
  void validate(const std::string& prefix = "servo.") const;
  /// The case-facing table (docs/DESIGN.md §7; defaults: the member initializers).
  static const params::Descriptor<ServoGains>& descriptor();
  /// The gains at cutting speed v (unchanged when reference_speed_m_s = 0 or v = 0).
  ServoGains at_speed(double v_m_s) const;
};

struct StateAccess;  // checkpoints (state_io.hpp, src/state.cpp)

class PidServo {
 public:
  explicit PidServo(const ServoGains& g);
  /// One control step of length dt with the current measurement; returns v_y [m/s].
  double update(double target_N_m, double measured_N_m, double dt_s);
  void reset();
  /// New gains without a bump: the integral is rescaled so that ki∫e is unchanged.
  void retune(const ServoGains& g);
  double filtered() const { return filtered_; }
  double integral() const { return integral_; }
  double output() const { return output_; }
  bool saturated() const { return saturated_; }
  const ServoGains& gains() const { return g_; }

 private:
  friend struct StateAccess;
  ServoGains g_;
  double filtered_ = 0.0, integral_ = 0.0, output_ = 0.0, slow_error_ = 0.0;
  bool started_ = false, saturated_ = false;
};

}  // namespace drillsim::dem
