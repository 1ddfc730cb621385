#pragma once
// Evaluation of single-cutter tests after the seed paper §2.2: raw forces split by a zero-phase
// low-pass filter into smoothed forces and noise; the noise checked (normality, spectral peak);
// the area of cut from the displacement signal and the cutter geometry; the first revolution(s)
// dropped; the smoothed forces regressed on the area of cut: drilling strength DS = Fn / A
// (axial), specific energy SE = Ft / A (tangential), aggressiveness Ft / Fn = SE / DS (Fig. 4).
// Across tests the three against RPM with the rate sensitivity (slope per RPM and per ln RPM).
#include "drillsim/labtest/geometry.hpp"
#include "drillsim/labtest/record.hpp"
#include "drillsim/labtest/signal.hpp"
#include "drillsim/labtest/stats.hpp"

#include <Eigen/Dense>

#include <string>
#include <vector>

namespace drillsim::labtest {

struct AnalysisOptions {
  double cutoff_Hz = 5.0;         ///< low-pass cutoff (-6 dB of the forward-backward pair)
  int filter_order = 4;           ///< Butterworth order of each pass
  int drop_revolutions = 1;       ///< revolutions after the first contact left out (§2.2)
  int blocks_per_revolution = 1;  ///< regression points per revolution (block means)
  bool through_origin = true;     ///< F = k A (DS, SE as defined: F / A); false: F = F0 + k A
  double confidence = 0.95;       ///< two-sided confidence level of every interval
  double normality_alpha = 0.01;  ///< noise is "normal" when the Jarque-Bera p >= this
  double tone_alpha = 1e-3;       ///< false-alarm probability of the tone check per channel
  double tone_min_dB = 6.0;       ///< smallest peak over the floor that counts as a tone
  int spectrum_segment = 256;     ///< Welch segment length [samples]
};

/// Revolutions a record may fall short of a whole number and still count it (rounding of the
/// recorded angle).
inline constexpr double kRevTolerance = 1e-6;

/// Regression points needed (2 through the origin, 3 with an intercept) and the revolutions a
/// record must cover from the first contact for them: drop + ceil(points / blocks per rev).
int min_blocks(const AnalysisOptions& o);
double required_revolutions(const AnalysisOptions& o);

/// The first contact (docs/CUTTER_TEST.md): index of the last sample at or before the time
/// the cutter enters the rock, or -1 when it never does. The zero-phase filter rings ahead of
/// a kink in the depth (the feed starting), so the smoothed depth turns positive up to a
/// filter length early; the contact is instead found where the smoothed depth rises through
/// h = max(6 sigma, 2 % of its largest value) (sigma: the raw depth's noise about it, from the
/// median absolute deviation) and 2h, and the line through those two points reaches 0.
Eigen::Index first_contact(const Eigen::VectorXd& time_s, const Eigen::VectorXd& raw_depth_m,
                           const Eigen::VectorXd& smoothed_depth_m);

/// Revolutions of the rock from the first contact (first_contact) to the end.
/// Needs the cutoff below the Nyquist frequency of the record (std::invalid_argument).
double revolutions_cut(const Record& r, const AnalysisOptions& o);

struct ChannelNoise {
  std::string name;  ///< "fn", "ft", "fr"
  Normality normality;
  bool normal = false;  ///< p_value >= normality_alpha
  Psd psd;
  Tone tone;  ///< searched at f >= 2 cutoff (where the noise is not attenuated by the split)
};

/// Block means over consecutive complete blocks of 1 / blocks_per_revolution revolutions
/// after the dropped ones: one regression point each. Whole revolutions (the default) average
/// out what repeats with the rock angle (a tilted sample, run-out of the rock plate).
struct Blocks {
  Eigen::VectorXd revolution, time_s, aoc_m2, doc_m, fn_N, ft_N, fr_N;  ///< revolution: centre
  Eigen::VectorXi samples;
};

struct TestResult {
  double sample_rate_Hz = 0, cut_start_s = 0, revolutions = 0;
  double rpm_measured = 0;          ///< mean rock speed over the analysed part
  Eigen::Index first_analysed = 0;  ///< first sample after the dropped revolutions
  /// Per sample: revolutions since the first contact (< 0 before it); smoothed penetration,
  /// groove depth, depth of cut, area of cut and smoothed forces.
  Eigen::VectorXd revolution, depth_m, groove_depth_m, doc_m, aoc_m2, fn_N, ft_N, fr_N;
  Blocks blocks;
  LineFit fn_fit, ft_fit;  ///< force [N] on area of cut [m2]
  double t_factor = kNaN;  ///< Student-t factor of the intervals (dof of the fits)
  double drilling_strength_Pa = kNaN, drilling_strength_se_Pa = kNaN,
         drilling_strength_ci_Pa = kNaN;
  double specific_energy_Pa = kNaN, specific_energy_se_Pa = kNaN, specific_energy_ci_Pa = kNaN;
  double cov_ds_se_Pa2 = kNaN;  ///< covariance of the two slopes (same blocks, correlated noise)
  double aggressiveness = kNaN, aggressiveness_se = kNaN,
         aggressiveness_ci = kNaN;  ///< delta method
  double mean_doc_m = kNaN, mean_aoc_m2 = kNaN, mean_fr_N = kNaN;
  std::vector<ChannelNoise> noise;  ///< fn, ft and (when recorded) fr
  bool all_normal = true, any_tone = false;
};

/// Throws std::invalid_argument when the record is too short for the options (check with
/// revolutions_cut / required_revolutions first for a user-facing message) or a block holds
/// fewer than 4 samples.
TestResult analyse_test(const Record& r, const CutterProfile& p, const AnalysisOptions& o);

/// One quantity (DS, SE, aggressiveness, ...) over tests at several RPM: weighted straight
/// lines against RPM and against ln RPM (weights 1 / se^2 when every se is positive and finite,
/// else unweighted), each with slope CI (t with n - 2 dof: needs 3 tests), and the linear fit
/// evaluated at the reference RPM. relative_slope = slope * rpm_ref / value(rpm_ref): the
/// beta of the drill-string law zeta(W) = zeta_ref [1 + beta (W / W_ref - 1)].
struct RateFit {
  LineFit linear, log;
  double linear_slope_ci = kNaN, log_slope_ci = kNaN;
  double reference_rpm = kNaN, value_ref = kNaN, value_ref_se = kNaN, relative_slope = kNaN;
};
RateFit fit_rate(const Eigen::VectorXd& rpm, const Eigen::VectorXd& value,
                 const Eigen::VectorXd& se, double reference_rpm, double confidence);

/// zeta = DS / SE of one test (the drill-string law's ds_ratio) with its delta-method standard
/// error from the two slopes' errors and their covariance:
/// (se_zeta / zeta)^2 = (se_DS / DS)^2 + (se_SE / SE)^2 - 2 Cov(DS, SE) / (DS SE).
struct Ratio {
  double value = kNaN, se = kNaN;
};
Ratio strength_ratio(const TestResult& r);

/// Inverse-variance weighted mean of values with standard errors (weight 1 where an error is
/// not positive and finite): SE of the bit-rock law over the tests.
double weighted_mean(const std::vector<double>& value, const std::vector<double>& se);

}  // namespace drillsim::labtest
