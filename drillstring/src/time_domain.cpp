#include "drillsim/drillstring/time_domain.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace drillsim::ds {

std::vector<double> state_tolerances(const DrillStringSystem& sys, double angle, double rate,
                                     double disp, double vel) {
  std::vector<double> a(sys.size(), disp);
  for (int i = 0; i < sys.nodes(); ++i) {
    if (sys.theta_index(i) >= 0) { a[sys.theta_index(i)] = angle; a[sys.theta_index(i) + 1] = rate; }
    if (sys.axial_index(i) >= 0) { a[sys.axial_index(i)] = disp; a[sys.axial_index(i) + 1] = vel; }
  }
  if (sys.delay_cells() > 0) {
    // The bit displacement and the surface cells differ by the per-blade depth h = d/N
    // (~1e-5..1e-4 m): keep their absolute error a small fraction of it.
    const double h = sys.operating_point().doc_m / sys.params().bit.blades;
    if (h > 0) {
      const double as = std::min(disp, 1e-4 * h);
      a[sys.axial_index(sys.nodes() - 1)] = as;
      for (int c = 0; c < sys.delay_cells(); ++c) a[sys.delay_index(c)] = as;
    }
  }
  return a;
}

namespace {
// The system in deviations z = y − y_s from a fixed reference state y_s (steady drilling):
// the integrator's error test weighs |z|, so the static twist and stretch (~0.5 m on a 1 km
// string) do not inflate rtol·|y| beyond the vibrations and the per-blade depth of cut
// (~1e-4 m). f and J are unchanged: z' = f(t, z + y_s), ∂f/∂z = ∂f/∂y.
class ShiftedSystem : public OdeSystem {
 public:
  ShiftedSystem(const DrillStringSystem& sys, Eigen::VectorXd ref) : sys_(sys), ref_(std::move(ref)), y_(ref_.size()) {}
  int size() const override { return sys_.size(); }
  void rhs(double t, const double* z, double* zd) const override { sys_.rhs(t, shift(z), zd); }
  bool jacobian(double t, const double* z, Eigen::MatrixXd& J) const override {
    return sys_.jacobian(t, shift(z), J);
  }
  bool sparse_jacobian(double t, const double* z, std::vector<Eigen::Triplet<double>>& J) const override {
    return sys_.sparse_jacobian(t, shift(z), J);
  }
  std::pair<int, int> bandwidth() const override { return sys_.bandwidth(); }
  bool velocity_pairs() const override { return sys_.velocity_pairs(); }
  /// The system's events, then (while armed) the integrator switch Ω_bit − Ω_switch.
  int num_events() const override { return sys_.num_events() + (armed_ ? 1 : 0); }
  void events(double t, const double* z, double* g) const override {
    const double* y = shift(z);
    sys_.events(t, y, g);
    if (armed_) g[sys_.num_events()] = sys_.node_omega(y, sys_.nodes() - 1) - switch_omega_;
  }
  const Eigen::VectorXd& reference() const { return ref_; }
  void arm_switch(double omega_rad_s) { armed_ = true; switch_omega_ = omega_rad_s; }
  void disarm_switch() { armed_ = false; }

 private:
  const double* shift(const double* z) const {
    y_ = Eigen::Map<const Eigen::VectorXd>(z, ref_.size()) + ref_;
    return y_.data();
  }
  const DrillStringSystem& sys_;
  Eigen::VectorXd ref_;
  mutable Eigen::VectorXd y_;  // one integrator calls one system from one thread
  bool armed_ = false;
  double switch_omega_ = 0.0;
};


Eigen::VectorXd reference_state(const DrillStringSystem& sys, StateOrigin origin) {
  const bool steady = origin == StateOrigin::SteadyState ||
                      (origin == StateOrigin::Auto && sys.delay_cells() > 0);
  // A PI top drive without integral gain has no steady twist (the angle is free).
  const bool defined = sys.params().top.mode != TopMode::PI || sys.params().top.ki_N_m > 0;
  return steady && defined ? sys.steady_state() : Eigen::VectorXd::Zero(sys.size());
}
}  // namespace

StateTolerances default_state_tolerances(const DrillStringSystem& sys) {
  StateTolerances t;
  if (sys.delay_cells() > 0) {
    // A bit-speed error δΩ integrates into a phase error δφ that shifts the surface the next
    // blade meets by (V/Ω)δφ, a depth error d·Nδφ/(2π): with the quasi-static defaults
    // ~0.02 % of d after 5 s at N = 20 (measured 0.017 %; WOB 15 % of its peak-to-peak). Ten
    // times tighter: 0.006 % and 5.5 % (docs/STRING_NUMERICS.md).
    t.angle_rad = 1e-8;
    t.rate_rad_s = 1e-6;
  }
  return t;
}

int default_max_order(const DrillStringSystem& sys, Method m) {
  // The discretised delay has lightly damped eigenvalues close to the imaginary axis, far
  // faster than the motion the step follows. BDF3-5 are only A(α)-stable (α = 86°, 73°, 52°;
  // Hairer & Wanner, Solving ODEs II, §V.2), so at large |λh| those eigenvalues grow
  // spuriously; BDF1-2 are A-stable. Measured at 400 cells: BDF ≤ 3 and CVODE's
  // stability-limit detection still give 0.3-1.2 % depth errors, BDF ≤ 2 0.006 %.
  return m == Method::BDF && sys.delay_cells() > 0 ? 2 : 0;
}

IntegratorOptions default_integrator_options(const DrillStringSystem& sys, Method m) {
  IntegratorOptions o;
  o.method = m;
  const StateTolerances t = default_state_tolerances(sys);
  o.atol = state_tolerances(sys, t.angle_rad, t.rate_rad_s, t.disp_m, t.vel_m_s);
  o.max_order = default_max_order(sys, m);
  return o;
}

TimeRunResult run_time(const DrillStringSystem& sys, Eigen::VectorXd y, const TimeRunOptions& opt,
                       const SampleFn& sample) {
  TimeRunResult res;
  const int b = sys.nodes() - 1;
  const int ib = sys.theta_index(b);
  if (ib >= 0) sys.set_sliding_direction(y[ib + 1] + sys.params().top.omega_rad_s() >= 0 ? 1 : -1);
  ShiftedSystem shifted(sys, reference_state(sys, opt.origin));
  const Eigen::VectorXd& ys = shifted.reference();
  Eigen::VectorXd z = y - ys;
  // Integrator switch: armed while the bit speed is above the threshold.
  bool pending = false;
  if (opt.after_switch) {
    const double f = opt.switch_bit_speed_fraction;
    if (!(f > 0 && f < 1)) throw std::invalid_argument("run_time: switch_bit_speed_fraction must be in (0, 1)");
    if (ib < 0) throw std::invalid_argument("run_time: an integrator switch needs a free bit node");
    const double w_switch = f * sys.params().top.omega_rad_s();
    pending = sys.node_omega(y.data(), b) > w_switch;
    if (pending) shifted.arm_switch(w_switch);
    else res.switch_time_s = 0.0, res.switch_state = y;
  }
  auto integ = make_integrator(shifted, pending || !opt.after_switch ? opt.integrator : *opt.after_switch, 0.0, z);
  IntegratorStats before;  // the first integrator's counters after a switch
  auto stats = [&] {
    if (res.switch_time_s <= 0.0) return integ->stats();
    IntegratorStats s = before;
    const IntegratorStats a = integ->stats();
    accumulate(s, a);
    s.last_step = a.last_step;
    std::ostringstream m;
    m << before.method << ", then " << a.method << " from t = " << res.switch_time_s << " s";
    s.method = m.str();
    return s;
  };
  const long n_samples = static_cast<long>(std::floor(opt.duration_s * opt.sample_rate_Hz + 1e-9));
  if (!sample(0.0, y)) { res.stopped = true; res.stats = stats(); return res; }
  double t = 0.0;
  for (long k = 1; k <= n_samples; ++k) {
    const double t_out = static_cast<double>(k) / opt.sample_rate_Hz;
    while (t < t_out) {
      const AdvanceResult r = integ->advance(t_out, z);
      y = z + ys;
      t = r.t;
      if (!r.root) break;
      const std::size_t ns = static_cast<std::size_t>(sys.num_events());
      if (pending && r.root_dir[ns] != 0) {
        // The switch: a new integrator from the root's state (z unchanged).
        pending = false;
        shifted.disarm_switch();
        before = integ->stats();
        res.switch_time_s = t;
        res.switch_state = y;
        integ = make_integrator(shifted, *opt.after_switch, t, z);
        if (ns == 0 || r.root_dir[0] == 0) continue;
      }
      // Event-driven stick: ω_bit reached 0 (stick, or a reversal when the string torque
      // exceeds the static limit) or, while stuck, the string torque reached the static limit
      // (slip in its direction). The mode changes and the integrator restarts (CVodeReInit).
      const double Ts = sys.law().static_torque_N_m(sys.law().doc_for_wob(0.0, sys.params().axial.wob_N));
      const double Tstr = sys.string_torque_on_bit(y.data());
      if (!sys.stuck()) {
        if (std::abs(Tstr) <= Ts) {
          sys.set_stuck(true);
          y[ib + 1] = -sys.params().top.omega_rad_s();  // φ̇_bit = 0 exactly
          ++res.stick_events;
        } else {
          sys.set_sliding_direction(Tstr > 0 ? 1 : -1);  // passes through zero speed
        }
      } else {
        sys.set_stuck(false);
        sys.set_sliding_direction(Tstr > 0 ? 1 : -1);
        ++res.slip_events;
      }
      z = y - ys;
      integ->reset(t, z);
    }
    if (!sample(t_out, y)) { res.stopped = true; t = t_out; break; }
  }
  res.t_end_s = t;
  res.stats = stats();
  return res;
}

}  // namespace drillsim::ds
