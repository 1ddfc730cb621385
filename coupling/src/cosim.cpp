// Inline co-simulation: live cutters and the drill string (cosim.hpp, docs/COUPLING.md §10).
#include "drillsim/coupling/cosim.hpp"

#include "drillsim/coupling/worker_pool.hpp"
#include "drillsim/dem/state_io.hpp"
#include "drillsim/util/text.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <numeric>
#include <sstream>
#include <type_traits>

namespace drillsim::coupling {

using util::num;

double whole_steps(double interval_s, double dt_s) {
  if (!(dt_s > 0)) return interval_s;
  return std::max(1.0, std::round(interval_s / dt_s)) * dt_s;
}

const char* to_string(CouplingScheme s) { return s == CouplingScheme::Hold ? "hold" : "extrapolate"; }

// ── analytic stand-in ──

AnalyticCutter::AnalyticCutter(std::shared_ptr<const CutterForceModel> model, double wear_m, double depth0_m)
    : model_(std::move(model)), wear_(wear_m), depth_(depth0_m) {
  if (!model_) throw std::invalid_argument("AnalyticCutter: no force model");
}

std::string AnalyticCutter::describe() const { return "analytic stand-in: " + model_->describe(); }

double AnalyticCutter::depth_for_fn(double v, double fn) const {
  if (!(fn > 0)) return 0.0;
  double lo = 0.0, hi = std::max(depth_, 1e-4);
  for (int i = 0; i < 200 && model_->at(v, hi, wear_, false).fn_N_m < fn; ++i) hi *= 2;
  for (int it = 0; it < 200 && hi - lo > 1e-14 * hi; ++it) {
    const double m = 0.5 * (lo + hi);
    (model_->at(v, m, wear_, false).fn_N_m < fn ? lo : hi) = m;
  }
  return 0.5 * (lo + hi);
}

void AnalyticCutter::warm_up(const CutterCommand& c, double) {
  if (c.force_control) depth_ = depth_for_fn(c.speed_m_s, c.target_fn_N_m);
  else depth_ = c.depth_end_m;
}

CutterResponse AnalyticCutter::advance(const CutterCommand& c) {
  CutterResponse r;
  r.steps = 1;
  r.duration_s = c.duration_s;
  r.travel_m = c.speed_m_s * c.duration_s;
  r.depth_start_m = depth_;
  const double d1 = c.force_control ? depth_for_fn(c.speed_m_s, c.target_fn_N_m) : c.depth_end_m;
  const double d0 = c.force_control ? d1 : depth_;
  // Gauss–Legendre on [0, 1]: nodes 1/2 ∓ √(3/5)/2, weights 5/18, 8/18, 5/18.
  const double g = 0.5 * std::sqrt(0.6);
  const double x[3] = {0.5 - g, 0.5, 0.5 + g}, w[3] = {5.0 / 18, 8.0 / 18, 5.0 / 18};
  double ft = 0, fn = 0, ft2 = 0, fn2 = 0, dm = 0;
  for (int i = 0; i < 3; ++i) {
    const double d = d0 + (d1 - d0) * x[i];
    double a = 0, b = 0;
    if (d > 0) {
      const CutterForces F = model_->at(c.speed_m_s, d, wear_, false);
      a = F.ft_N_m;
      b = F.fn_N_m;
      evaluations_ += 1;
    }
    ft += w[i] * a;
    fn += w[i] * b;
    ft2 += w[i] * a * a;
    fn2 += w[i] * b * b;
    dm += w[i] * d;
  }
  r.ft_N_m = ft;
  r.fn_N_m = fn;
  r.ft_sd_N_m = std::sqrt(std::max(0.0, ft2 - ft * ft));
  r.fn_sd_N_m = std::sqrt(std::max(0.0, fn2 - fn * fn));
  r.mean_depth_m = dm;
  depth_ = d1;
  r.depth_end_m = d1;
  return r;
}

void AnalyticCutter::save_state(std::ostream& os) const {
  dem::StateWriter w(os);
  w.tag("analytic cutter");
  w.put(wear_);
  w.put(depth_);
  w.put(evaluations_);
}

void AnalyticCutter::load_state(std::istream& is) {
  dem::StateReader r(is);
  r.tag("analytic cutter");
  r.expect("wear flat", wear_);
  r.get(depth_);
  r.get(evaluations_);
}

// ── DEM cutter ──

void DemCutter::save_state(std::ostream& os) const { run_->save_state(os); }

void DemCutter::load_state(std::istream& is) {
  run_ = std::make_unique<dem::CuttingRun>(dem::CuttingRun::restore(run_->params(), is));
}

std::unique_ptr<DemCutter> DemCutter::restore(const dem::CuttingParams& p, std::istream& is) {
  return std::make_unique<DemCutter>(std::make_unique<dem::CuttingRun>(dem::CuttingRun::restore(p, is)));
}

DemCutter::DemCutter(std::unique_ptr<dem::CuttingRun> run) : run_(std::move(run)) {
  if (!run_) throw std::invalid_argument("DemCutter: no cutting run");
}

double DemCutter::time_step_s() const { return run_->simulation().time_step(); }

double DemCutter::work() const { return static_cast<double>(run_->counters().particle_steps); }

std::string DemCutter::describe() const {
  return "DEM cutter: " + std::to_string(run_->simulation().size()) + " grains, dt " + num(time_step_s()) + " s";
}

void DemCutter::warm_up(const CutterCommand& c, double distance_m) {
  run_->set_speed(c.speed_m_s);
  if (c.force_control) run_->set_force_target(c.target_fn_N_m);
  else run_->set_depth(c.depth_end_m, 0.0);
  if (distance_m > 0 && c.speed_m_s > 0) run_->advance_distance(distance_m);
}

CutterResponse DemCutter::advance(const CutterCommand& c) {
  dem::IntervalCommand ic;
  ic.duration_s = c.duration_s;
  ic.speed_m_s = c.speed_m_s;
  ic.control = c.force_control ? dem::AxialControl::ConstantForce : dem::AxialControl::ConstantDepth;
  ic.depth_of_cut_m = c.depth_end_m;
  ic.target_force_N_m = c.target_fn_N_m;
  const dem::IntervalResult q = run_->advance_interval(ic);
  CutterResponse r;
  r.steps = q.steps;
  r.duration_s = q.duration_s;
  r.ft_N_m = q.ft_N_m.mean;
  r.fn_N_m = q.fn_N_m.mean;
  r.ft_sd_N_m = q.ft_N_m.std_dev;
  r.fn_sd_N_m = q.fn_N_m.std_dev;
  r.travel_m = q.travel_end_m - q.travel_start_m;
  r.depth_start_m = q.depth_start_m;
  r.depth_end_m = q.depth_end_m;
  r.mean_depth_m = q.mean_depth_m;
  if (!std::isfinite(r.ft_N_m) || !std::isfinite(r.fn_N_m))
    throw dem::DomainError("the cutter forces are not finite (Ft " + num(r.ft_N_m) + ", Fn " + num(r.fn_N_m) + " N/m)");
  return r;
}

// ── groups ──

std::vector<LiveGroup> live_groups(const MapBitLaw& law, int K) {
  std::vector<MapBitLaw::Group> g = law.groups();
  const int n = static_cast<int>(g.size());
  if (K < 1 || K > n)
    throw std::invalid_argument("live cutters K = " + std::to_string(K) + " outside [1, " + std::to_string(n) +
                                "] (the bit design's cutter groups of equal radius, depth share and wear)");
  std::stable_sort(g.begin(), g.end(), [](const auto& a, const auto& b) { return a.radius_m < b.radius_m; });
  double total = 0;
  for (const auto& x : g) total += x.radius_m * x.width_m;
  // Contiguous sets: cut where the cumulative torque weight passes k/K of the total, keeping at
  // least one group per set.
  std::vector<LiveGroup> out;
  int i = 0;
  double cum = 0;
  for (int k = 0; k < K; ++k) {
    LiveGroup L;
    double rw = 0, r2w = 0, srw = 0, lrw = 0;
    const double goal = total * (k + 1) / K;
    double wear0 = g[static_cast<std::size_t>(i)].wear_m;
    do {
      const auto& x = g[static_cast<std::size_t>(i)];
      const double t = x.radius_m * x.width_m;
      rw += t;
      r2w += x.radius_m * t;
      srw += x.share * t;
      lrw += x.wear_m * t;
      L.wob_weight_m += x.width_m;
      if (x.wear_m != wear0) L.mixed_wear = true;
      L.cutters.insert(L.cutters.end(), x.cutters.begin(), x.cutters.end());
      cum += t;
      ++i;
    } while (i < n && (n - i) > (K - k - 1) && (cum < goal * (1 - 1e-12) || k == K - 1));
    L.torque_weight_m2 = rw;
    L.radius_m = rw > 0 ? r2w / rw : 0.0;
    L.share = rw > 0 ? srw / rw : 0.0;
    L.wear_m = rw > 0 ? lrw / rw : 0.0;
    std::sort(L.cutters.begin(), L.cutters.end());
    out.push_back(std::move(L));
  }
  return out;
}

// ── the string with external bit loads ──

// The string's ODE with the bit law's loads replaced by given ones, linear in time:
// f(t, y) + (T(t) − TOB_law(y)) r_T + (W(t) − WOB_law(y)) r_W, r_T, r_W the responses to a unit
// bit torque and WOB. The state is the deviation from steady drilling (error control on the
// vibrations). The Jacobian is the string's without the bit-law terms (the loads do not depend on
// the state within an interval).
struct CoSimulation::Loads : public ds::OdeSystem {
  const ds::DrillStringSystem& sys;
  Eigen::VectorXd ys, rT, rW;
  std::vector<int> iT, iW;
  double tc = 0, T0 = 0, Tr = 0, W0 = 0, Wr = 0;
  mutable Eigen::VectorXd y;

  explicit Loads(const ds::DrillStringSystem& s) : sys(s), ys(s.steady_state()), rT(s.unit_bit_torque_response()),
                                                   rW(s.unit_wob_response()) {
    for (int i = 0; i < rT.size(); ++i) {
      if (rT[i] != 0) iT.push_back(i);
      if (rW[i] != 0) iW.push_back(i);
    }
    y.resize(ys.size());
  }
  int size() const override { return sys.size(); }
  void rhs(double t, const double* z, double* yd) const override {
    for (int i = 0; i < y.size(); ++i) y[i] = z[i] + ys[i];
    sys.rhs(t, y.data(), yd);
    const ds::BitLoad L = sys.bit_load(y.data());
    const double dT = T0 + Tr * (t - tc) - L.tob_N_m;
    for (int i : iT) yd[i] += dT * rT[i];
    if (sys.has_axial()) {
      const double dW = W0 + Wr * (t - tc) - L.wob_N;
      for (int i : iW) yd[i] += dW * rW[i];
    }
  }
  bool jacobian(double, const double* z, Eigen::MatrixXd& J) const override {
    for (int i = 0; i < y.size(); ++i) y[i] = z[i] + ys[i];
    sys.jacobian_without_bit(y.data(), J);
    return true;
  }
  bool sparse_jacobian(double t, const double* z, std::vector<Eigen::Triplet<double>>& J) const override {
    for (int i = 0; i < y.size(); ++i) y[i] = z[i] + ys[i];
    if (!sys.sparse_jacobian(t, y.data(), J)) return false;
    for (const auto& s : sys.bit_sensitivity(y.data())) {
      for (int i : iT) J.emplace_back(i, s.column, -s.dT * rT[i]);
      for (int i : iW) J.emplace_back(i, s.column, -s.dW * rW[i]);
    }
    return true;
  }
  std::pair<int, int> bandwidth() const override { return sys.bandwidth(); }
};

CoSimulation::CoSimulation(const ds::DrillStringSystem& sys, std::vector<LiveGroup> groups,
                           std::vector<std::unique_ptr<LiveCutter>> cutters, const CosimOptions& opt, Eigen::VectorXd y0)
    : sys_(sys), groups_(std::move(groups)), cutters_(std::move(cutters)), opt_(opt), y_(std::move(y0)) {
  if (cutters_.empty()) throw std::invalid_argument("co-simulation: no live cutters");
  if (cutters_.size() != groups_.size())
    throw std::invalid_argument("co-simulation: " + std::to_string(cutters_.size()) + " cutters for " +
                                std::to_string(groups_.size()) + " groups");
  if (!(opt_.interval_s > 0) || !std::isfinite(opt_.interval_s))
    throw std::invalid_argument("co-simulation: coupling interval " + num(opt_.interval_s) + " s must be > 0");
  if (!(opt_.duration_s > 0)) throw std::invalid_argument("co-simulation: duration " + num(opt_.duration_s) + " s must be > 0");
  if (sys_.options().event_stick)
    throw std::invalid_argument("co-simulation: event-driven stick is not supported inline (use the regularised sign)");
  for (const auto& c : cutters_) {
    const double dt = c->time_step_s();
    if (dt > 0 && std::abs(opt_.interval_s / dt - std::round(opt_.interval_s / dt)) > 1e-6 * (opt_.interval_s / dt))
      throw std::invalid_argument("co-simulation: coupling interval " + num(opt_.interval_s) +
                                  " s is not a whole number of the cutter's steps of " + num(dt) + " s");
  }
  if (y_.size() != sys_.size()) throw std::invalid_argument("co-simulation: initial state of the wrong size");
  ode_ = std::make_unique<Loads>(sys_);
  n_intervals_ = std::max<long>(1, std::lround(opt_.duration_s / opt_.interval_s));
  resp_.resize(cutters_.size());
  speed_.resize(cutters_.size());
}

CoSimulation::~CoSimulation() = default;

bool CoSimulation::done() const { return done_ >= n_intervals_; }

std::vector<CutterCommand> CoSimulation::commands(double omega, double doc_end) const {
  const double eps = opt_.regularisation_rad_s;
  const double a = eps > 0 ? std::sqrt(omega * omega + eps * eps) : std::abs(omega);
  const bool force = !sys_.has_axial();
  double Wtot = 0;
  for (const auto& g : groups_) Wtot += g.wob_weight_m;
  std::vector<CutterCommand> cmd(groups_.size());
  for (std::size_t k = 0; k < groups_.size(); ++k) {
    CutterCommand& c = cmd[k];
    c.duration_s = opt_.interval_s;
    c.speed_m_s = groups_[k].radius_m * a;
    c.force_control = force;
    c.depth_end_m = groups_[k].share * std::max(0.0, doc_end);
    c.target_fn_N_m = force ? sys_.params().axial.wob_N / Wtot : 0.0;
  }
  return cmd;
}

void CoSimulation::forces(const std::vector<CutterResponse>& r, double omega, double& tob, double& wob) const {
  const double eps = opt_.regularisation_rad_s;
  const double sgn = eps > 0 ? std::tanh(omega / eps) : (omega > 0 ? 1.0 : (omega < 0 ? -1.0 : 0.0));
  double T = 0, W = 0;
  for (std::size_t k = 0; k < groups_.size(); ++k) {  // fixed order: thread-count independent
    T += groups_[k].torque_weight_m2 * r[k].ft_N_m;
    W += groups_[k].wob_weight_m * r[k].fn_N_m;
  }
  tob = sgn * T;
  wob = W;
}

void CoSimulation::advance_cutters(const std::vector<CutterCommand>& cmd, std::vector<CutterResponse>& out) {
  const std::size_t K = cutters_.size();
  out.assign(K, CutterResponse{});
  std::vector<std::exception_ptr> err(K);
  // Remote cutters get their commands first, so that they run while the local ones do.
  std::vector<std::size_t> local;
  for (std::size_t k = 0; k < K; ++k) {
    if (!cutters_[k]->remote()) {
      local.push_back(k);
      continue;
    }
    try {
      cutters_[k]->post(cmd[k]);
    } catch (...) {
      err[k] = std::current_exception();
    }
  }
  auto one = [&](std::size_t k) {
    try {
      out[k] = cutters_[k]->advance(cmd[k]);
    } catch (...) {
      err[k] = std::current_exception();
    }
  };
  // Every cutter runs its interval (a failure is kept per cutter and reported below, so all
  // cutters reach the interval's end and the failure names its cutter).
  PoolOptions po;
  po.threads = static_cast<int>(std::min<std::size_t>(std::max<std::size_t>(1, local.size()),
                                                      static_cast<std::size_t>(std::max(1, opt_.threads))));
  run_tasks(local.size(), po, [&](int) -> PoolTask {
    return [&](std::size_t i) {
      one(local[i]);
      return true;
    };
  });
  for (std::size_t k = 0; k < K; ++k) {
    if (!cutters_[k]->remote() || err[k]) continue;
    try {
      out[k] = cutters_[k]->collect();
    } catch (...) {
      err[k] = std::current_exception();
    }
  }
  for (std::size_t k = 0; k < K; ++k)
    if (err[k]) {
      try {
        std::rethrow_exception(err[k]);
      } catch (const std::exception& e) {
        throw CutterFailure(static_cast<int>(k), "live cutter " + std::to_string(k + 1) + " (r = " +
                                                     num(groups_[k].radius_m) + " m) failed: " + e.what());
      }
    }
}

void CoSimulation::start(double warmup_m) {
  if (started_) throw std::logic_error("CoSimulation::start called twice");
  started_ = true;
  const int b = sys_.nodes() - 1;
  const double w0 = sys_.node_omega(y_.data(), b);
  const double d0 = sys_.has_axial() ? sys_.doc(y_.data()) : 0.0;
  std::vector<CutterCommand> cmd = commands(w0, d0);
  std::vector<std::exception_ptr> err(cutters_.size());
  for (std::size_t k = 0; k < cutters_.size(); ++k) {
    try {
      cutters_[k]->warm_up(cmd[k], warmup_m);
    } catch (const std::exception& e) {
      throw CutterFailure(static_cast<int>(k), "live cutter " + std::to_string(k + 1) + " failed while warming up: " + e.what());
    }
  }
  std::vector<CutterResponse> r;
  advance_cutters(cmd, r);
  forces(r, w0, tob1_, wob1_);
  tob2_ = tob1_;
  wob2_ = wob1_;
  c1_ = c2_ = 0.0;
  have_ = 1;
  t_ = 0.0;
  integ_ = ds::make_integrator(*ode_, opt_.integrator, t_, y_ - ode_->ys);
}

long CoSimulation::integrator_steps() const { return steps_before_ + (integ_ ? integ_->stats().steps : 0); }

// ── checkpoints ──

namespace {
constexpr std::uint32_t kCosimStateVersion = 1;

using dem::transfer;

template <class IO, class R>
void io_record(IO& io, R& r) {
  transfer(io, r.t_start_s, r.t_end_s, r.omega_bit_rad_s, r.omega_bit_mean_rad_s, r.omega_top_rad_s, r.doc_m, r.v_bit_m_s,
          r.top_torque_N_m, r.tob_applied_N_m, r.wob_applied_N, r.tob_cutters_N_m, r.wob_cutters_N, r.work_string_torque_J,
          r.work_string_axial_J, r.work_cutters_torque_J, r.work_cutters_axial_J);
}
template <class IO, class R>
void io_response(IO& io, R& r) {
  transfer(io, r.steps, r.duration_s, r.ft_N_m, r.fn_N_m, r.ft_sd_N_m, r.fn_sd_N_m, r.travel_m, r.depth_start_m, r.depth_end_m,
          r.mean_depth_m);
}
}  // namespace

CoSimulation::Checkpoint CoSimulation::checkpoint() const {
  if (!started_) throw std::logic_error("CoSimulation::checkpoint before start");
  Checkpoint c;
  std::ostringstream os;
  dem::StateWriter w(os);
  w.tag("drillsim cosim master");
  w.put(kCosimStateVersion);
  w.put<std::uint64_t>(cutters_.size());
  w.put<std::int64_t>(y_.size());
  w.put(opt_.interval_s);
  w.put(static_cast<int>(opt_.scheme));
  w.put(std::vector<double>(y_.data(), y_.data() + y_.size()));
  transfer(w, t_, done_, reversed_, tob1_, tob2_, wob1_, wob2_, c1_, c2_, have_);
  w.put<std::uint64_t>(rec_.size());
  for (const auto& r : rec_) io_record(w, r);
  for (std::size_t k = 0; k < cutters_.size(); ++k) {
    w.put<std::uint64_t>(resp_[k].size());
    for (const auto& r : resp_[k]) io_response(w, r);
    w.put(speed_[k]);
  }
  w.put(integrator_steps());
  w.tag("end cosim master");
  if (!w.good()) throw dem::StateError("saving the co-simulation state failed (stream error)");
  c.master = os.str();
  for (const auto& x : cutters_) {
    std::ostringstream cs;
    x->save_state(cs);
    c.cutters.push_back(cs.str());
  }
  return c;
}

void CoSimulation::resume(const std::string& master) {
  if (started_) throw std::logic_error("CoSimulation::resume after start");
  std::istringstream is(master);
  dem::StateReader r(is);
  r.tag("drillsim cosim master");
  r.expect("format version", kCosimStateVersion);
  r.expect("live cutters", static_cast<std::uint64_t>(cutters_.size()));
  r.expect("string states", static_cast<std::int64_t>(y_.size()));
  r.expect("coupling interval [s]", opt_.interval_s);
  r.expect("scheme (0 hold, 1 extrapolate)", static_cast<int>(opt_.scheme));
  std::vector<double> y;
  r.get(y);
  if (static_cast<Eigen::Index>(y.size()) != y_.size()) throw dem::StateError("saved string state of the wrong size");
  transfer(r, t_, done_, reversed_, tob1_, tob2_, wob1_, wob2_, c1_, c2_, have_);
  auto count = [&] {
    const auto n = r.get<std::uint64_t>();
    if (n > r.left()) throw dem::StateError("saved co-simulation state: a count of " + std::to_string(n) + " runs past its end");
    return static_cast<std::size_t>(n);
  };
  rec_.assign(count(), IntervalRecord{});
  for (auto& x : rec_) io_record(r, x);
  for (std::size_t k = 0; k < cutters_.size(); ++k) {
    resp_[k].assign(count(), CutterResponse{});
    for (auto& x : resp_[k]) io_response(r, x);
    r.get(speed_[k]);
  }
  r.get(steps_before_);
  r.tag("end cosim master");
  if (done_ > n_intervals_)
    throw std::invalid_argument("co-simulation: the checkpoint holds " + std::to_string(done_) + " intervals, more than the " +
                                std::to_string(n_intervals_) + " of this run's duration");
  for (long i = 0; i < y_.size(); ++i) y_[i] = y[static_cast<std::size_t>(i)];
  started_ = true;
  integ_ = ds::make_integrator(*ode_, opt_.integrator, t_, y_ - ode_->ys);
}

void CoSimulation::step() {
  if (!started_) throw std::logic_error("CoSimulation::step before start");
  if (done()) return;
  const double h = opt_.interval_s;
  const double t0 = t_, t1 = t0 + h, tm = t0 + 0.5 * h;
  const int b = sys_.nodes() - 1;
  const double wref = sys_.operating_point().omega_rad_s;
  const double vref = sys_.has_axial() ? sys_.operating_point().rop_m_s : 0.0;
  const bool axial = sys_.has_axial();
  auto phi = [&](const Eigen::VectorXd& y, double t) { return y[sys_.theta_index(b)] + wref * t; };
  auto xb = [&](const Eigen::VectorXd& y, double t) { return axial ? y[sys_.axial_index(b)] + vref * t : 0.0; };
  // 1. The string over [t0, t1] with the applied loads: held, or extrapolated from the last two
  //    interval means (at their midpoints t0 − h/2 and t0 − 3h/2).
  Loads& L = *ode_;
  // The start's loads (at the start state) count as taken at t = 0, every interval's at its
  // midpoint.
  L.tc = c1_;
  L.T0 = tob1_;
  L.W0 = wob1_;
  const bool ex = opt_.scheme == CouplingScheme::Extrapolate && have_ >= 2;
  L.Tr = ex ? (tob1_ - tob2_) / (c1_ - c2_) : 0.0;
  L.Wr = ex ? (wob1_ - wob2_) / (c1_ - c2_) : 0.0;
  integ_->reset(t0, y_ - L.ys);
  Eigen::VectorXd z;
  integ_->advance(tm, z);
  const Eigen::VectorXd ym = z + L.ys;
  integ_->advance(t1, z);
  const Eigen::VectorXd y1 = z + L.ys;
  IntervalRecord R;
  R.t_start_s = t0;
  R.t_end_s = t1;
  // Work of the linear load a + r (t − tc) over the interval: a Δψ + r[(t1 − tc) Δψ − ∫ψ dt],
  // ψ = q − q(t0), ∫ψ by Simpson (exact for the held load, where r = 0).
  auto work = [&](double a, double r, double q0, double qm, double q1) {
    const double pm = qm - q0, pe = q1 - q0;
    return a * pe + r * ((t1 - L.tc) * pe - h / 6.0 * (4.0 * pm + pe));
  };
  const double p0 = phi(y_, t0), pm = phi(ym, tm), p1 = phi(y1, t1);
  R.work_string_torque_J = work(L.T0, L.Tr, p0, pm, p1);
  R.work_string_axial_J = axial ? work(L.W0, L.Wr, xb(y_, t0), xb(ym, tm), xb(y1, t1)) : 0.0;
  R.tob_applied_N_m = L.T0 + L.Tr * (tm - L.tc);
  R.wob_applied_N = axial ? L.W0 + L.Wr * (tm - L.tc) : sys_.params().axial.wob_N;
  const double wmean = (p1 - p0) / h;
  R.omega_bit_mean_rad_s = wmean;
  R.omega_bit_rad_s = sys_.node_omega(y1.data(), b);
  R.omega_top_rad_s = sys_.node_omega(y1.data(), 0);
  R.v_bit_m_s = axial ? sys_.node_axial_velocity(y1.data(), b) : 0.0;
  R.top_torque_N_m = sys_.top_torque(y1.data());
  R.doc_m = axial ? sys_.doc(y1.data()) : std::nan("");
  R.tob_cutters_N_m = R.wob_cutters_N = std::nan("");
  y_ = y1;
  t_ = t1;
  ++done_;
  if (wmean < 0) ++reversed_;
  // 2. The cutters replay the interval.
  const std::vector<CutterCommand> cmd = commands(wmean, axial ? R.doc_m : 0.0);
  std::vector<CutterResponse> r;
  try {
    advance_cutters(cmd, r);
  } catch (...) {
    rec_.push_back(R);
    throw;
  }
  double tob = 0, wob = 0;
  forces(r, wmean, tob, wob);
  R.tob_cutters_N_m = tob;
  R.wob_cutters_N = wob;
  for (std::size_t k = 0; k < groups_.size(); ++k) {
    const LiveGroup& g = groups_[k];
    R.work_cutters_torque_J += g.torque_weight_m2 / g.radius_m * r[k].ft_N_m * r[k].travel_m;
    if (axial && g.share > 0)
      R.work_cutters_axial_J += g.wob_weight_m * r[k].fn_N_m * (r[k].mean_depth_m / g.share) * r[k].travel_m /
                                (2.0 * M_PI * g.radius_m);
    resp_[k].push_back(r[k]);
    speed_[k].push_back(cmd[k].speed_m_s);
  }
  rec_.push_back(R);
  // 3. The means of this interval are the loads of the next.
  tob2_ = tob1_;
  wob2_ = wob1_;
  c2_ = c1_;
  tob1_ = tob;
  wob1_ = wob;
  c1_ = tm;
  have_ = std::min(have_ + 1, 2);
}

// Over the intervals the cutters completed (a failed interval has string work only).
double CoSimulation::work_string_J() const {
  double s = 0;
  for (const auto& r : rec_)
    if (std::isfinite(r.tob_cutters_N_m)) s += r.work_string_torque_J + r.work_string_axial_J;
  return s;
}
double CoSimulation::work_cutters_J() const {
  double s = 0;
  for (const auto& r : rec_)
    if (std::isfinite(r.tob_cutters_N_m)) s += r.work_cutters_torque_J + r.work_cutters_axial_J;
  return s;
}
double CoSimulation::energy_balance_rel_error() const {
  const double s = work_string_J();
  return s != 0 ? std::abs(work_cutters_J() - s) / std::abs(s) : std::nan("");
}

}  // namespace drillsim::coupling
