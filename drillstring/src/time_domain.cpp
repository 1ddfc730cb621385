#include "drillsim/drillstring/time_domain.hpp"

#include <cmath>

namespace drillsim::ds {

std::vector<double> state_tolerances(const DrillStringSystem& sys, double angle, double rate,
                                     double disp, double vel) {
  std::vector<double> a(sys.size(), disp);
  for (int i = 0; i < sys.nodes(); ++i) {
    if (sys.theta_index(i) >= 0) { a[sys.theta_index(i)] = angle; a[sys.theta_index(i) + 1] = rate; }
    if (sys.axial_index(i) >= 0) { a[sys.axial_index(i)] = disp; a[sys.axial_index(i) + 1] = vel; }
  }
  return a;
}

TimeRunResult run_time(const DrillStringSystem& sys, Eigen::VectorXd y, const TimeRunOptions& opt,
                       const SampleFn& sample) {
  TimeRunResult res;
  const int b = sys.nodes() - 1;
  const int ib = sys.theta_index(b);
  if (ib >= 0) sys.set_sliding_direction(y[ib + 1] + sys.params().top.omega_rad_s() >= 0 ? 1 : -1);
  auto integ = make_integrator(sys, opt.integrator, 0.0, y);
  const long n_samples = static_cast<long>(std::floor(opt.duration_s * opt.sample_rate_Hz + 1e-9));
  if (!sample(0.0, y)) { res.stopped = true; res.stats = integ->stats(); return res; }
  double t = 0.0;
  for (long k = 1; k <= n_samples; ++k) {
    const double t_out = static_cast<double>(k) / opt.sample_rate_Hz;
    while (t < t_out) {
      const AdvanceResult r = integ->advance(t_out, y);
      t = r.t;
      if (!r.root) break;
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
      integ->reset(t, y);
    }
    if (!sample(t_out, y)) { res.stopped = true; t = t_out; break; }
  }
  res.t_end_s = t;
  res.stats = integ->stats();
  return res;
}

}  // namespace drillsim::ds
