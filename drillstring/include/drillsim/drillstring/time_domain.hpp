#pragma once
// Time integration of a DrillStringSystem with uniform output sampling and the event-driven
// stick–slip switch (CVodeRootInit roots → mode change → CVodeReInit via Integrator::reset).
#include "drillsim/drillstring/ode.hpp"
#include "drillsim/drillstring/system.hpp"

#include <functional>

namespace drillsim::ds {

struct TimeRunOptions {
  double duration_s = 1.0;
  double sample_rate_Hz = 2000.0;
  IntegratorOptions integrator;
};

struct TimeRunResult {
  IntegratorStats stats;
  double t_end_s = 0.0;
  bool stopped = false;   ///< the sample callback asked to stop (e.g. Ctrl-C)
  long stick_events = 0;  ///< event mode: transitions slip → stick
  long slip_events = 0;   ///< event mode: transitions stick → slip
};

/// Called at t = 0, 1/fs, 2/fs, ...; return false to stop early.
using SampleFn = std::function<bool(double t, const Eigen::VectorXd& y)>;

/// Absolute tolerances per state entry: angles, angular rates, displacements, velocities and
/// surface heights get their own scale.
std::vector<double> state_tolerances(const DrillStringSystem& sys, double angle_rad, double rate_rad_s,
                                     double disp_m, double vel_m_s);

TimeRunResult run_time(const DrillStringSystem& sys, Eigen::VectorXd y0, const TimeRunOptions& opt,
                       const SampleFn& sample);

}  // namespace drillsim::ds
