#pragma once
// Inline co-simulation of live single cutters and the drill string (docs/COUPLING.md §10).
//
// K live cutters stand for the bit's cutters: live cutter k stands for a set of the bit law's
// groups (cutters of equal radius, depth share and wear), with the force-map path's scaling
//   TOB = sgn(Ω̄) Σ_k R_k Ft_k,  R_k = Σ_{j∈k} r_j w_j;   WOB = Σ_k W_k Fn_k,  W_k = Σ_{j∈k} w_j,
// so that with K = all groups the inline bit law is MapBitLaw's with the map replaced by the
// cutters (the sign and |Ω| regularised as there, map_bit_law.hpp).
//
// Scheme: explicit staggered, the string leads. Over interval k, [t_k, t_k + h]:
//  1. the string is integrated with the bit loads of the cutters' last interval(s), either
//     held (T = T_{k−1}: first order in h) or extrapolated linearly in time from the two last
//     interval means, each taken at its interval's midpoint
//     (T = T_{k−1} + (T_{k−1} − T_{k−2})(t − t_{k−1/2})/h: second order); the integrator is
//     reset at every boundary (the applied load jumps or kinks there);
//  2. each cutter replays the string's bit motion of that interval: speed r_k |Ω̄|_ε with
//     Ω̄ = Δφ_bit/h the mean bit speed, the depth of cut ramped linearly from s_k d(t_k) to
//     s_k d(t_k + h) (d the string's depth per revolution), or for a string at constant WOB a
//     normal-force target per unit length WOB/Σ_k W_k;
//  3. their interval means give T_k, W_k for the next interval.
// A reversing bit is represented as the map law represents it: the rock resists whichever way
// the bit turns, so the cutter keeps cutting forward at r|Ω̄|_ε (the 2D domain has one cutting
// direction) and the torque takes the sign of Ω̄.
//
// Energy (verification): the work of the cutter forces in their domains,
//   E_cut = Σ_k Σ_g (R_g/r_g) Ft_g travel_g + W_g Fn_g (d̄_g/s_g) travel_g/(2π r_g)
// (tangential work, and the normal force over the bit advance that the cutter's depth and
// travel stand for), against the work the applied TOB and WOB do on the string's bit,
//   E_str = Σ_k ∫ TOB dφ_bit + ∫ WOB dx_bit
// (exact for the held load, Simpson for the extrapolated one). Without axial DOFs (constant
// WOB) only the torque parts are compared.
#include "drillsim/coupling/force_map.hpp"
#include "drillsim/coupling/map_bit_law.hpp"
#include "drillsim/dem/cutting.hpp"
#include "drillsim/drillstring/ode.hpp"
#include "drillsim/drillstring/system.hpp"

#include <iosfwd>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace drillsim::coupling {

/// What a live cutter is told for one coupling interval.
struct CutterCommand {
  double duration_s = 0.0;
  double speed_m_s = 0.0;      ///< tangential, held over the interval; ≥ 0
  bool force_control = false;
  double depth_end_m = 0.0;    ///< depth control: reached at the end by a linear ramp
  double target_fn_N_m = 0.0;  ///< force control: normal force per unit length
};

/// Interval means and in-interval spreads (standard deviation of the per-step values).
struct CutterResponse {
  std::size_t steps = 0;
  double duration_s = 0.0;
  double ft_N_m = 0.0, fn_N_m = 0.0, ft_sd_N_m = 0.0, fn_sd_N_m = 0.0;
  double travel_m = 0.0;
  double depth_start_m = 0.0, depth_end_m = 0.0, mean_depth_m = 0.0;
};

class LiveCutter {
 public:
  virtual ~LiveCutter() = default;
  /// Time step of the cutter's own integration (the DEM step); 0: any duration.
  virtual double time_step_s() const = 0;
  /// Before coupling: cut `distance_m` at the command's speed and depth (DEM: engage the rock
  /// and pass the entry transient). The analytic stand-in needs none.
  virtual void warm_up(const CutterCommand& c, double distance_m) = 0;
  virtual CutterResponse advance(const CutterCommand& c) = 0;
  virtual std::string describe() const = 0;
  /// Particle-steps (DEM) or evaluations so far: the cost counter.
  virtual double work() const = 0;
  /// Checkpoints (dem/state_io.hpp blobs): the cutter's whole state, between intervals; a cutter
  /// built with the same parameters that loads it continues bitwise. load_state throws
  /// dem::StateError for a blob that does not read back or belongs to another kind of cutter.
  virtual void save_state(std::ostream& os) const = 0;
  virtual void load_state(std::istream& is) = 0;
  /// A cutter that another process runs (the app's MPI ranks): CoSimulation hands it its
  /// command with post() on the calling thread before the local cutters run, and takes the
  /// response with collect() after them, also on the calling thread (so only that thread talks
  /// to the other process); advance() is then never called. warm_up() may return before the
  /// warm-up is done (a failure then comes with the next collect()).
  virtual bool remote() const { return false; }
  virtual void post(const CutterCommand&) {}
  virtual CutterResponse collect() { throw std::logic_error("LiveCutter::collect on a local cutter"); }
};

/// The analytic stand-in: a single-cutter force model (the synthetic rate law) evaluated along
/// the command. Depth control: the mean over the linear depth ramp (3-point Gauss–Legendre,
/// exact for forces of degree ≤ 5 in d) at the held speed; the spread is that of the force along
/// the ramp. Force control: the depth with Fn(v, d) = target (bracketed bisection to 1e-14
/// relative; no servo lag).
class AnalyticCutter : public LiveCutter {
 public:
  AnalyticCutter(std::shared_ptr<const CutterForceModel> model, double wear_m, double depth0_m);
  double time_step_s() const override { return 0.0; }
  void warm_up(const CutterCommand& c, double) override;
  CutterResponse advance(const CutterCommand& c) override;
  std::string describe() const override;
  double work() const override { return evaluations_; }
  double depth_m() const { return depth_; }
  void save_state(std::ostream& os) const override;
  void load_state(std::istream& is) override;

 private:
  double depth_for_fn(double v, double fn) const;
  std::shared_ptr<const CutterForceModel> model_;
  double wear_, depth_;
  double evaluations_ = 0.0;
};

/// A live DEM cutter: a dem::CuttingRun (the conveyor steady-state domain) driven interval by
/// interval through advance_interval. A DomainError or ParameterError inside the run
/// propagates (the co-simulation stops as failed).
class DemCutter : public LiveCutter {
 public:
  explicit DemCutter(std::unique_ptr<dem::CuttingRun> run);
  double time_step_s() const override;
  void warm_up(const CutterCommand& c, double distance_m) override;
  CutterResponse advance(const CutterCommand& c) override;
  std::string describe() const override;
  double work() const override;
  const dem::CuttingRun& run() const { return *run_; }
  void save_state(std::ostream& os) const override;
  /// Replaces the run by the one in the blob (dem::CuttingRun::restore with this run's params).
  void load_state(std::istream& is) override;
  /// A DEM cutter straight from a saved state: no specimen, no set-up, no settling.
  static std::unique_ptr<DemCutter> restore(const dem::CuttingParams& p, std::istream& is);

 private:
  std::unique_ptr<dem::CuttingRun> run_;
};

/// Live cutter k: the set of the bit's cutters it stands for and its scaling.
struct LiveGroup {
  double radius_m = 0.0;          ///< representative radius Σ r² w / Σ r w (the torque-weighted mean)
  double share = 0.0;             ///< depth share, torque-weighted mean of s_j
  double wear_m = 0.0;            ///< wear flat, torque-weighted mean
  double torque_weight_m2 = 0.0;  ///< R_k = Σ r_j w_j
  double wob_weight_m = 0.0;      ///< W_k = Σ w_j
  bool mixed_wear = false;        ///< the set holds cutters of different wear flats
  std::vector<int> cutters;       ///< 0-based indices into the bit design
};

/// The bit law's groups sorted by radius and split into K contiguous sets of nearly equal
/// torque weight (K = groups: one set per group, the force-map path's sum exactly). Throws
/// std::invalid_argument for K outside [1, groups].
std::vector<LiveGroup> live_groups(const MapBitLaw& law, int K);

enum class CouplingScheme { Hold, Extrapolate };
const char* to_string(CouplingScheme s);

struct CosimOptions {
  double interval_s = 1e-4;     ///< coupling interval h (a whole number of cutter steps)
  double duration_s = 1e-2;
  CouplingScheme scheme = CouplingScheme::Hold;
  double regularisation_rad_s = 0.01;  ///< Ω_ε of the torque sign (as the map law's)
  int threads = 1;              ///< cutters advanced concurrently; results do not depend on it
  ds::IntegratorOptions integrator;
};

/// One coupling interval of the string (values at its end unless named mean).
struct IntervalRecord {
  double t_start_s = 0.0, t_end_s = 0.0;
  double omega_bit_rad_s = 0.0, omega_bit_mean_rad_s = 0.0, omega_top_rad_s = 0.0;
  double doc_m = 0.0;            ///< depth of cut per revolution the cutters were driven to
  double v_bit_m_s = 0.0;        ///< axial bit velocity (0 without axial DOFs)
  double top_torque_N_m = 0.0;
  double tob_applied_N_m = 0.0, wob_applied_N = 0.0;  ///< interval means of the applied loads
  double tob_cutters_N_m = 0.0, wob_cutters_N = 0.0;  ///< from this interval's cutter forces (NaN if failed)
  double work_string_torque_J = 0.0, work_string_axial_J = 0.0;
  double work_cutters_torque_J = 0.0, work_cutters_axial_J = 0.0;
};

/// Thrown when a live cutter fails; the interval's string record is kept.
class CutterFailure : public std::runtime_error {
 public:
  CutterFailure(int cutter, const std::string& what) : std::runtime_error(what), cutter_(cutter) {}
  int cutter() const { return cutter_; }

 private:
  int cutter_;
};

class CoSimulation {
 public:
  /// sys must outlive this (its bit law gives the start only: y0 is usually its steady state).
  /// Throws std::invalid_argument: no cutters, groups and cutters of different counts, a
  /// non-positive interval or duration, event-driven stick (not supported inline), or an
  /// interval that is not a whole number of a cutter's steps (round it first: whole_steps()).
  CoSimulation(const ds::DrillStringSystem& sys, std::vector<LiveGroup> groups,
               std::vector<std::unique_ptr<LiveCutter>> cutters, const CosimOptions& opt, Eigen::VectorXd y0);
  ~CoSimulation();
  /// Run the cutters at y0's kinematics for warmup distance (each its own; DEM engagement),
  /// then one interval whose means the first string interval holds. Call once, before step().
  void start(double warmup_m);
  /// One coupling interval (string, then cutters). Throws CutterFailure or ds::IntegrationError.
  void step();
  bool done() const;
  double time_s() const { return t_; }
  const Eigen::VectorXd& state() const { return y_; }
  const std::vector<IntervalRecord>& records() const { return rec_; }
  /// Per cutter, per interval: command speed and the response.
  const std::vector<std::vector<CutterResponse>>& responses() const { return resp_; }
  const std::vector<std::vector<double>>& speeds() const { return speed_; }
  const std::vector<LiveGroup>& groups() const { return groups_; }
  const std::vector<std::unique_ptr<LiveCutter>>& cutters() const { return cutters_; }
  /// Totals over the intervals done: E_str, E_cut (torque + axial) and |E_cut − E_str|/|E_str|.
  double work_string_J() const;
  double work_cutters_J() const;
  double energy_balance_rel_error() const;
  long integrator_steps() const;
  long reversed_intervals() const { return reversed_; }
  long intervals_done() const { return done_; }
  long intervals_total() const { return n_intervals_; }

  /// A checkpoint between intervals (after start(), never inside step()): the master's state
  /// (string state and time, the last two interval loads of the hold/extrapolation, the records
  /// so far, the integrator's step count) and each cutter's blob. The string integrator is
  /// restarted at every interval boundary, so nothing else carries over.
  struct Checkpoint {
    std::string master;
    std::vector<std::string> cutters;
  };
  Checkpoint checkpoint() const;
  /// Instead of start(): continue from a checkpoint's master state, the cutters (given to the
  /// constructor) already restored from theirs. The result equals the uninterrupted run's
  /// bitwise. Throws dem::StateError when the state belongs to another set-up (cutter count,
  /// string size, interval, scheme) or does not read back, std::invalid_argument when it holds
  /// more intervals than this run's duration.
  void resume(const std::string& master);

 private:
  struct Loads;
  void advance_cutters(const std::vector<CutterCommand>& cmd, std::vector<CutterResponse>& out);
  std::vector<CutterCommand> commands(double omega_mean, double doc_end) const;
  void forces(const std::vector<CutterResponse>& r, double omega_mean, double& tob, double& wob) const;

  const ds::DrillStringSystem& sys_;
  std::vector<LiveGroup> groups_;
  std::vector<std::unique_ptr<LiveCutter>> cutters_;
  CosimOptions opt_;
  std::unique_ptr<Loads> ode_;
  std::unique_ptr<ds::Integrator> integ_;
  Eigen::VectorXd y_, y_ss_;
  double t_ = 0.0;
  long n_intervals_ = 0, done_ = 0, reversed_ = 0;
  double tob1_ = 0, tob2_ = 0, wob1_ = 0, wob2_ = 0;  ///< last two interval means (k−1, k−2)
  double c1_ = 0, c2_ = 0;                            ///< the times they stand for
  int have_ = 0;                                      ///< how many of them are real
  std::vector<IntervalRecord> rec_;
  std::vector<std::vector<CutterResponse>> resp_;
  std::vector<std::vector<double>> speed_;
  long steps_before_ = 0;  ///< integrator steps of the run before a resume
  bool started_ = false;
};

/// The interval rounded to a whole number of steps of length dt (at least one); dt = 0: as given.
double whole_steps(double interval_s, double dt_s);

}  // namespace drillsim::coupling
