#pragma once
// Statistics of the cutting time series and chip detection (docs/DESIGN.md §2 outputs, §5 accuracy).
//
// Means of correlated samples: a DEM force signal is strongly autocorrelated (chips form over
// many samples), so σ/√n would understate the error. Two estimators are computed:
//  - batch means: batches of m samples, m doubled from 1 until the lag-1 autocorrelation of the
//    batch means falls below 0.1 (keeping ≥ 10 batches); SE = sd(batch means)/√b;
//  - integrated autocorrelation time τ_int = ½ + Σ_k ρ(k), summed up to the first lag M with
//    M ≥ 5 τ_int(M) (Sokal's automatic window); SE = sd·√(2τ_int/n), n_eff = n/(2τ_int).
// The reported se is the larger of the two (both are biased low on short series).
// For AR(1) with coefficient φ: τ_int = (1+φ)/(2(1−φ)).
#include "drillsim/dem/simulation.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace drillsim::dem {

struct MeanEstimate {
  double mean = 0.0;
  double se = 0.0;        ///< max(se_batch, se_iat)
  double se_batch = 0.0;
  double se_iat = 0.0;
  double std_dev = 0.0;   ///< of the samples
  double tau_int = 0.5;   ///< integrated autocorrelation time [samples]
  double n_eff = 0.0;     ///< n/(2 τ_int)
  std::size_t n = 0, batches = 0, batch_size = 0;
  bool batches_converged = false;  ///< lag-1 criterion met with ≥ 10 batches
};

/// Mean and its standard error (see the file comment). n < 2 gives se = NaN.
MeanEstimate estimate_mean(std::span<const double> x);
/// Correlation of the errors of the means of two series of the same samples: the correlation
/// of their batch means at the larger of the two estimates' batch sizes (both means carry the
/// same chip events, so their errors move together). 0 with fewer than 3 batches.
double mean_error_correlation(std::span<const double> a, std::span<const double> b, std::size_t batch_size);
/// Ratio of means r = ā/b̄; its error from the linearised series (a − r b)/b̄ (delta method,
/// keeps the a–b correlation).
MeanEstimate estimate_ratio(std::span<const double> a, std::span<const double> b);

/// MSER truncation (White 1997) on batches of `batch` samples: the start index d (a multiple of
/// batch, at most half the series) minimising Σ_{j≥d}(y_j − ȳ_d)²/(n − d)².
std::size_t mser_truncation(std::span<const double> x, std::size_t batch = 5);

/// Steady window on the cutter travel. Detected: from first contact + skip (skip_distance_m, or
/// skip_depths × depth of cut when that is 0); then, by `method`, the start moves later while
/// the transient is still visible; the end is the end of the series.
///  - RunningMean (default): candidate starts k every 5 % of the rest (up to half of it); the
///    first k where the mean of the next 20 % agrees with the mean of everything after it within
///    2 combined standard errors (autocorrelation-aware), for Ft and Fn. A chip burst is within
///    its own error bar and does not move the start; a decaying transient does.
///  - Mser: MSER-5 on Ft and Fn (the later of the two). It minimises the variance of the rest,
///    so on intermittent chip forces it tends to cut off random bursts: use with care.
///  - Skip: the skip only.
/// User: [user_start_m, user_end_m] of travel (both ≥ 0) overrides the detection.
struct SteadyWindowParams {
  enum class Method { Skip, RunningMean, Mser };
  double skip_depths = 2.0;      ///< transient length in depths of cut; ≥ 0
  double skip_distance_m = 0.0;  ///< > 0 overrides skip_depths
  Method method = Method::RunningMean;
  double user_start_m = -1.0, user_end_m = -1.0;  ///< travel window; < 0 = detect
  std::size_t min_samples = 20;  ///< fewer → window flagged not usable
  void validate(const std::string& prefix = "steady.") const;
  /// The case-facing table (docs/DESIGN.md §7; defaults: the member initializers).
  static const params::Descriptor<SteadyWindowParams>& descriptor();
  bool user() const { return user_start_m >= 0.0 && user_end_m >= 0.0; }
};

struct SteadyWindow {
  std::size_t begin = 0, end = 0;  ///< sample indices [begin, end)
  double start_travel_m = 0.0, end_travel_m = 0.0;
  bool user = false;
  bool usable = false;   ///< ≥ min_samples samples
  /// First and second halves agree within 2 combined standard errors for Ft and Fn (a drift
  /// or a transient still inside the window fails this).
  bool settled = false;
  std::string note;
};

/// travel: cutter travel per sample [m]; contacts: cutter contacts per sample (first > 0 is
/// the first contact); depth: depth of cut per sample [m].
SteadyWindow detect_steady_window(std::span<const double> travel, std::span<const double> ft,
                                  std::span<const double> fn, std::span<const double> depth,
                                  std::span<const std::uint32_t> contacts, const SteadyWindowParams& p);

/// Drift of a force over the travel: least-squares slope on batch means (batches at least as
/// long as the series' own batch size, so the means are nearly independent; ≥ 8 batches), with
/// the slope's standard error from the residuals and z = slope/se.
struct DriftEstimate {
  double slope_per_m = 0.0;     ///< [N/m per m of travel]
  double se_per_m = 0.0;
  double z = 0.0;
  double relative_change = 0.0; ///< slope × window length / mean
  std::size_t batches = 0;
  /// Two-sided 95 % quantile of Student's t with batches − 2 degrees of freedom: the z beyond
  /// which the drift is significant (2.0 … 2.45 for 100 … 8 batches, 1.96 in the limit).
  double z_critical = 0.0;
};
DriftEstimate estimate_drift(std::span<const double> travel_m, std::span<const double> x, std::size_t batch);

/// Stationarity of a steady window: drift of Fn and Ft, the force correlation length (travel
/// between effectively independent samples, 2 τ_int × sample spacing, the larger of Ft and Fn),
/// the means over `stretches` consecutive equal stretches, and the verdict: stationary unless
/// |z| exceeds the drift's t quantile (95 %, two-sided) for Fn or Ft. When the batch means did
/// not decorrelate (the series is short for its correlation), the verdict carries a note.
struct Stationarity {
  DriftEstimate fn, ft;
  double correlation_length_m = 0.0;
  std::vector<double> stretch_start_m, stretch_end_m;
  std::vector<MeanEstimate> stretch_fn, stretch_ft;
  bool stationary = false;
  bool evaluated = false;  ///< false: too few samples (< 16) to judge
  std::string note;
};
Stationarity assess_stationarity(std::span<const double> travel_m, std::span<const double> ft,
                                 std::span<const double> fn, std::size_t stretches = 4);

/// Forces while the cutter face is within half_width_m of a join (of recycled rock) against
/// the forces away from every join: the join must not show. One mean per crossing (so the
/// spread between joins is in the error), against the mean away from all joins (other_x_m: the
/// joins of another kind, left out of "away"): z = (mean of crossings − away)/√(s²/n + se²).
/// Evaluated with ≥ 3 crossings of ≥ 4 samples each and ≥ 16 samples away.
struct JoinCrossing {
  std::size_t joins = 0;           ///< crossings used
  double half_width_m = 0.0;
  MeanEstimate fn_near, ft_near;   ///< mean and SE over the crossings' means
  MeanEstimate fn_away, ft_away;
  double z_fn = 0.0, z_ft = 0.0;
  bool evaluated = false;
};
JoinCrossing join_crossing(std::span<const double> face_x_m, std::span<const double> ft, std::span<const double> fn,
                           std::span<const double> joins_x_m, std::span<const double> other_x_m, double half_width_m);

/// Specific energy SE = Ft/(d·t) and drilling strength DS = Fn/(d·t) (seed §2.2 after [25],
/// t = 1 m): ratios of means with the delta-method error (d may vary at constant force).
MeanEstimate specific_energy(std::span<const double> ft_N_m, std::span<const double> depth_m);
MeanEstimate drilling_strength(std::span<const double> fn_N_m, std::span<const double> depth_m);

// ───────────────────────────────────── chips ────────────────────────────────────────

/// Bonded clusters (connected components of the intact-bond graph over n particles): label per
/// particle, labels numbered by their lowest particle index.
std::vector<std::uint32_t> bond_clusters(std::size_t n, std::span<const std::uint32_t> bond_i,
                                         std::span<const std::uint32_t> bond_j, std::span<const std::uint8_t> intact);

/// The same over the simulation's bonds.
std::vector<std::uint32_t> bond_clusters(const Simulation& sim);

/// Chips: bonded clusters, other than the block (the largest cluster), with at least
/// min_particles particles. Smaller separated clusters are grains (pulverised material). Only
/// particles with counted[i] != 0 are considered (e.g. those bonded at set-up, so unbonded
/// rattlers of the packing are not grains); empty = all. With cut_layer given (1 = the particle
/// started in the layer the cutter removes), a large cluster most of whose particles started
/// outside the layer is a fragment (the block cracked through), not a chip.
struct ChipStats {
  std::size_t chips = 0;
  std::size_t chip_particles = 0;
  std::size_t fragments = 0;            ///< cracked-off pieces of the block below the cut layer
  std::size_t fragment_particles = 0;
  std::size_t grains = 0;           ///< separated clusters below min_particles
  std::size_t grain_particles = 0;
  std::size_t block_particles = 0;
  std::vector<std::size_t> chip_sizes;  ///< particles per chip, descending
  /// Separated clusters by size: histogram[k] counts sizes in [2^k, 2^(k+1)) (grains included).
  std::vector<std::size_t> size_histogram;
};
ChipStats find_chips(std::size_t n, std::span<const std::uint32_t> bond_i, std::span<const std::uint32_t> bond_j,
                     std::span<const std::uint8_t> intact, std::size_t min_particles,
                     std::span<const std::uint8_t> counted = {}, std::span<const std::uint8_t> cut_layer = {});
ChipStats find_chips(const Simulation& sim, std::size_t min_particles, std::span<const std::uint8_t> counted = {},
                     std::span<const std::uint8_t> cut_layer = {});

}  // namespace drillsim::dem
