#pragma once
// Time integration of a DrillStringSystem with uniform output sampling and the event-driven
// stick–slip switch (CVodeRootInit roots → mode change → CVodeReInit via Integrator::reset).
#include "drillsim/drillstring/ode.hpp"
#include "drillsim/drillstring/system.hpp"

#include <functional>
#include <optional>

namespace drillsim::ds {

/// What the integrator's state is measured from (the sample callback always gets the state).
///  - SteadyState: the deviation from steady drilling (DrillStringSystem::steady_state()), so
///    that rtol acts on the vibrations, not on the static twist and stretch;
///  - Absolute: the state itself;
///  - Auto: SteadyState with the regenerative delay (there the ~0.5 m static stretch let
///    rtol·|U| swamp the per-blade depth), Absolute otherwise (measured on the HFTO run of
///    docs/PERFORMANCE.md, the deviations needed rtol 1e-7 where the state met 1 % at 1e-6).
enum class StateOrigin { Auto, SteadyState, Absolute };

struct TimeRunOptions {
  double duration_s = 1.0;
  double sample_rate_Hz = 2000.0;
  IntegratorOptions integrator;
  StateOrigin origin = StateOrigin::Auto;
  /// Integrator switch (docs/PERFORMANCE.md, HFTO time run): when set, `integrator` runs until
  /// the bit speed first falls to switch_bit_speed_fraction × the set speed (a root of
  /// Ω_bit − f Ω_ref), and the run continues from that root with a new integrator built from
  /// these options, started at the root's state unchanged. Meant for an explicit method in the
  /// linear growth phase (cheapest while the bit speed stays away from 0) and BDF in the limit
  /// cycle, where regularised friction near Ω_bit = 0 is stiff. A start at or below the
  /// threshold starts with these options.
  std::optional<IntegratorOptions> after_switch;
  double switch_bit_speed_fraction = 0.5;  ///< f, in (0, 1)
};

struct TimeRunResult {
  /// Both integrators' counters summed after a switch (method: "<first>, then <second> from
  /// t = <switch_time_s> s").
  IntegratorStats stats;
  double t_end_s = 0.0;
  bool stopped = false;   ///< the sample callback asked to stop (e.g. Ctrl-C)
  long stick_events = 0;  ///< event mode: transitions slip → stick
  long slip_events = 0;   ///< event mode: transitions stick → slip
  double switch_time_s = -1.0;  ///< when the integrator switched; −1 without a switch
  Eigen::VectorXd switch_state; ///< the state the second integrator started from (empty without)
};

/// Called at t = 0, 1/fs, 2/fs, ...; return false to stop early.
using SampleFn = std::function<bool(double t, const Eigen::VectorXd& y)>;

/// Absolute tolerances per state entry: angles, angular rates, displacements, velocities and
/// surface heights get their own scale. Regenerative model: the bit displacement and the
/// surface cells get min(disp_m, 1e-4 h), h the steady per-blade depth of cut.
std::vector<double> state_tolerances(const DrillStringSystem& sys, double angle_rad, double rate_rad_s,
                                     double disp_m, double vel_m_s);

/// Absolute tolerances per kind of state (on deviations from steady drilling).
struct StateTolerances {
  double angle_rad = 1e-7, rate_rad_s = 1e-5, disp_m = 1e-8, vel_m_s = 1e-6;
};
/// The defaults that go with rtol = 1e-6: as above, but angle 1e-8 rad and rate 1e-6 rad/s
/// with the regenerative delay (the bit's phase sets where the next blade meets the surface).
StateTolerances default_state_tolerances(const DrillStringSystem& sys);
/// Default order limit (IntegratorOptions::max_order): 2 for BDF with the regenerative delay,
/// else 0 (the method's own).
int default_max_order(const DrillStringSystem& sys, Method m);
/// rtol 1e-6 with the two defaults above. Measured against a tight Dormand–Prince reference on
/// a 1.2 km string (5 and 20 blades, 100 and 400 cells, 120 rpm, 5 s): depth of cut within
/// 0.01 %, WOB within 6 % of its peak-to-peak (tests/drillstring/test_regenerative.cpp).
IntegratorOptions default_integrator_options(const DrillStringSystem& sys, Method m = Method::BDF);

TimeRunResult run_time(const DrillStringSystem& sys, Eigen::VectorXd y0, const TimeRunOptions& opt,
                       const SampleFn& sample);

}  // namespace drillsim::ds
