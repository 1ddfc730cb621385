// Cutting speed, rate models C/D and the axial-force PID servo (see cutting_control.hpp).
#include "drillsim/dem/cutting_control.hpp"

#include "drillsim/dem/error.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

namespace drillsim::dem {

double CuttingSpeed::value() const {
  return speed_m_s > 0.0 ? speed_m_s : 2.0 * std::numbers::pi * track_radius_m * rpm / 60.0;
}

void CuttingSpeed::validate(const std::string& pre) const {
  require_non_negative(pre + "speed_m_s", speed_m_s);
  if (speed_m_s == 0.0) {
    require_positive(pre + "rpm", rpm);
    require_positive(pre + "track_radius_m", track_radius_m);
  }
  // The explicit scheme needs the cutter to move less than a small fraction of a particle per
  // step; 50 m/s is far above drilling speeds (1–3 m/s at the gauge).
  require_range(pre + "value (m/s)", value(), 1e-6, 50.0);
}

const params::Descriptor<CuttingRateModel>& CuttingRateModel::descriptor() {
  using P = CuttingRateModel;
  using K = RateModel;
  static const params::Descriptor<P> d{
      "rate.",
      {params::enumeration<&P::kind>(
           "rate_model", "none", std::vector<std::pair<std::string, K>>{{"none", K::None}, {"C", K::BondStrength}, {"D", K::YieldOverlap}},
           "rate dependency (seed 3.4): none; C: sigma_c(v) linear in v; D: delta_p(v) linear in v (needs elastoplastic)")
           .named("kind"),
       params::real<&P::reference_speed_m_s>("rate_reference_speed_m_s", "m/s", 1.0, 0, 1e3,
                                             "reference speed v_ref of the rate model", true)
           .named("reference_speed_m_s"),
       params::real<&P::bond_strength_slope_s_m>("rate_tensile_strength_slope_s_m", "s/m", 0.0, -1e6, 1e6,
                                                 "C: sigma_c(v) = sigma_c [1 + slope (v - v_ref)]")
           .named("bond_strength_slope_s_m"),
       params::real<&P::yield_overlap_slope_s>("rate_yield_overlap_slope_s", "s", 0.0, -1e3, 1e3,
                                               "D: delta_p(v) = yield_overlap_m + slope (v - v_ref)")
           .named("yield_overlap_slope_s")}};
  return d;
}

void CuttingRateModel::validate(const std::string& pre) const {
  check_fields(*this, descriptor(), pre);
  require_positive(pre + "yield_overlap_ref_m", yield_overlap_ref_m);
}

const char* CuttingRateModel::name(Kind k) { return rate_model_name(k).c_str(); }

const std::string& rate_model_name(RateModel m) {
  return params::enum_name(*CuttingRateModel::descriptor().find("rate_model"), static_cast<int>(m));
}

RateModel parse_rate_model(const std::string& name) {
  try {
    return params::parse_enum<RateModel>(*CuttingRateModel::descriptor().find("rate_model"), name, "rate.");
  } catch (const params::FieldError& e) {
    throw ParameterError(e.field(), e.value(), e.allowed(), "not a rate model: \"" + name + "\"", e.key());
  }
}

RateFactors CuttingRateModel::factors(double v, double base_dp) const {
  // The engine's linear laws (laws.hpp RateDependency), with the other strategy switched off.
  RateDependency r;
  r.reference_speed_m_s = reference_speed_m_s;
  r.yield_overlap_ref_m = base_dp;
  switch (kind) {
    case Kind::None: return {1.0, base_dp};
    case Kind::BondStrength: r.tensile_strength_slope_s_m = bond_strength_slope_s_m; break;
    case Kind::YieldOverlap:
      r.yield_overlap_ref_m = yield_overlap_ref_m;
      r.yield_overlap_slope_s = yield_overlap_slope_s;
      break;
  }
  return rate_factors(r, v);
}

const params::Descriptor<ServoGains>& ServoGains::descriptor() {
  using P = ServoGains;
  const P d0;
  static const params::Descriptor<P> d{
      "servo.",
      {params::real<&P::kp>("servo_kp", "m/s per N/m", d0.kp, 0, 1, "servo proportional gain (at servo_reference_speed_m_s)")
           .named("kp"),
       params::real<&P::ki>("servo_ki", "m/s2 per N/m", d0.ki, 0, 1e3, "servo integral gain").named("ki"),
       params::real<&P::kd>("servo_kd", "m per N/m", d0.kd, 0, 1, "servo derivative gain (on the measurement)").named("kd"),
       params::real<&P::filter_time_s>("servo_filter_time_s", "s", d0.filter_time_s, 0, 1,
                                       "low-pass time constant on Fn (0 = raw)")
           .named("filter_time_s"),
       params::real<&P::max_speed_m_s>("servo_max_speed_m_s", "m/s", d0.max_speed_m_s, 0, 100, "vertical cutter speed limit",
                                       true)
           .named("max_speed_m_s"),
       params::real<&P::reference_speed_m_s>("servo_reference_speed_m_s", "m/s", d0.reference_speed_m_s, 0, 100,
                                             "speed the gains hold at (scaled with the cutting speed; 0 = no scaling)")
           .named("reference_speed_m_s")}};
  return d;
}

void ServoGains::validate(const std::string& pre) const {
  require_non_negative(pre + "kp", kp);
  require_non_negative(pre + "ki", ki);
  require_non_negative(pre + "kd", kd);
  if (kp == 0.0 && ki == 0.0) throw ParameterError(pre + "kp", kp, "> 0 (or ki > 0)", "a servo needs a gain");
  require_non_negative(pre + "filter_time_s", filter_time_s);
  require_positive(pre + "max_speed_m_s", max_speed_m_s);
  require_non_negative(pre + "reference_speed_m_s", reference_speed_m_s);
}

ServoGains ServoGains::at_speed(double v) const {
  if (reference_speed_m_s <= 0.0 || !(v > 0.0)) return *this;
  const double s = v / reference_speed_m_s;
  ServoGains g = *this;
  g.kp = kp * s;
  g.ki = ki * s * s;
  g.filter_time_s = filter_time_s / s;
  g.max_speed_m_s = max_speed_m_s * s;
  return g;
}

void PidServo::retune(const ServoGains& g) {
  g.validate();
  if (g_.ki > 0.0 && g.ki > 0.0) integral_ *= g_.ki / g.ki;
  else integral_ = 0.0;
  g_ = g;
}

PidServo::PidServo(const ServoGains& g) : g_(g) { g_.validate(); }

void PidServo::reset() {
  filtered_ = integral_ = output_ = slow_error_ = 0.0;
  started_ = saturated_ = false;
}

double PidServo::update(double target, double measured, double dt) {
  const double prev = filtered_;
  if (!started_) {
    filtered_ = measured;
    slow_error_ = target - measured;
    started_ = true;
  } else if (g_.filter_time_s > 0.0) {
    filtered_ += (measured - filtered_) * (dt / (g_.filter_time_s + dt));  // backward-Euler low-pass
  } else {
    filtered_ = measured;
  }
  const double e = target - filtered_;
  const double deriv = dt > 0.0 ? (filtered_ - prev) / dt : 0.0;
  // Conditional integration, judged on the slow error: the integral stops while the error that
  // persists over the PI time constant kp/ki would push the output further into saturation
  // (the approach, the first engagement), but keeps the short force spikes of chipping. Judged
  // on the instantaneous error it left those spikes (all far above the target, all saturating)
  // out of ∫e, and the cuts settled with their mean Fn ~10 % above the target (test: plant with
  // skewed noise).
  if (g_.ki > 0.0 && g_.kp > 0.0) {
    const double tau = g_.kp / g_.ki;
    slow_error_ += (e - slow_error_) * (dt / (tau + dt));
  } else {
    slow_error_ = e;
  }
  const double es = slow_error_;
  const double u_slow = g_.kp * es + g_.ki * integral_;
  const bool push_out = (u_slow >= g_.max_speed_m_s && es > 0.0) || (u_slow <= -g_.max_speed_m_s && es < 0.0);
  if (!push_out && g_.ki > 0.0) {
    integral_ += e * dt;
    const double lim = g_.max_speed_m_s / g_.ki;
    integral_ = std::clamp(integral_, -lim, lim);
  }
  const double u = g_.kp * e + g_.ki * integral_ - g_.kd * deriv;
  saturated_ = std::abs(u) >= g_.max_speed_m_s;
  output_ = -std::clamp(u, -g_.max_speed_m_s, g_.max_speed_m_s);
  return output_;
}

}  // namespace drillsim::dem
