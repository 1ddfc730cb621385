// Per-test evaluation and the fits over RPM (seed paper §2.2, Fig. 3 and 4).
#include "drillsim/labtest/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace drillsim::labtest {

int min_blocks(const AnalysisOptions& o) {
  return o.through_origin ? 2 : 3;
}

double required_revolutions(const AnalysisOptions& o) {
  return o.drop_revolutions +
         std::ceil(static_cast<double>(min_blocks(o)) / std::max(1, o.blocks_per_revolution));
}

Eigen::Index first_contact(const Eigen::VectorXd& t, const Eigen::VectorXd& raw, const Eigen::VectorXd& smooth) {
  const Eigen::Index n = smooth.size();
  if (n == 0 || raw.size() != n || t.size() != n) return -1;
  const double top = smooth.maxCoeff();
  if (!(top > 0)) return -1;
  // Noise of the raw depth: 1.4826 × the median absolute deviation from the smoothed depth.
  std::vector<double> dev(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) dev[static_cast<std::size_t>(i)] = std::abs(raw[i] - smooth[i]);
  std::nth_element(dev.begin(), dev.begin() + n / 2, dev.end());
  const double sigma = 1.4826 * dev[static_cast<std::size_t>(n / 2)];
  const double h = std::max(6.0 * sigma, 0.02 * top);
  Eigen::Index i1 = -1, i2 = -1;
  for (Eigen::Index i = 0; i < n && i2 < 0; ++i) {
    if (i1 < 0 && smooth[i] >= h) i1 = i;
    if (i1 >= 0 && smooth[i] >= 2 * h) i2 = i;
  }
  if (i1 < 0) return -1;
  if (i1 == 0) return 0;
  if (i2 <= i1) return std::max<Eigen::Index>(0, i1 - 1);
  // The contact time: where the line through (t1, d1) and (t2, d2) reaches depth 0.
  const double d1 = smooth[i1], d2 = smooth[i2];
  const double t0 = d2 > d1 ? t[i1] - d1 * (t[i2] - t[i1]) / (d2 - d1) : t[i1];
  Eigen::Index k = i1;
  while (k > 0 && t[k] > t0) --k;
  return k;
}

namespace {

struct Smoothed {
  std::vector<Biquad> sos;
  double settle = 0;
  Eigen::VectorXd depth;
  Eigen::Index start = -1;  ///< first contact
};

Smoothed smooth_depth(const Record& r, const AnalysisOptions& o) {
  Smoothed s;
  s.sos = butterworth_lowpass(o.filter_order, o.cutoff_Hz, r.sample_rate_Hz);
  s.settle = settle_samples(o.filter_order, o.cutoff_Hz, r.sample_rate_Hz);
  s.depth = filtfilt(s.sos, r.depth_m, s.settle);
  s.start = first_contact(r.time_s, r.depth_m, s.depth);
  return s;
}

}  // namespace

double revolutions_cut(const Record& r, const AnalysisOptions& o) {
  const Smoothed s = smooth_depth(r, o);
  if (s.start < 0) return 0.0;
  return (r.angle_rad[r.angle_rad.size() - 1] - r.angle_rad[s.start]) / (2 * M_PI);
}

TestResult analyse_test(const Record& r, const CutterProfile& p, const AnalysisOptions& o) {
  const Smoothed s = smooth_depth(r, o);
  if (s.start < 0) throw std::invalid_argument(r.source + ": the cutter never enters the rock");
  const Eigen::Index n = r.time_s.size();
  TestResult t;
  t.sample_rate_Hz = r.sample_rate_Hz;
  t.cut_start_s = r.time_s[s.start];
  t.depth_m = s.depth;
  t.fn_N = filtfilt(s.sos, r.fn_N, s.settle);
  t.ft_N = filtfilt(s.sos, r.ft_N, s.settle);
  t.fr_N = r.has_radial ? filtfilt(s.sos, r.fr_N, s.settle) : Eigen::VectorXd::Zero(n);
  t.revolution = (r.angle_rad.array() - r.angle_rad[s.start]) / (2 * M_PI);
  t.revolutions = t.revolution[n - 1];
  const CutTrack track = cut_track(p, r.angle_rad, s.depth);
  t.groove_depth_m = track.groove_depth_m;
  t.doc_m = track.doc_m;
  t.aoc_m2 = track.aoc_m2;
  if (t.revolutions < required_revolutions(o) - kRevTolerance)
    throw std::invalid_argument(r.source + ": too few revolutions for the options");

  // Block means after the dropped revolutions; only complete blocks.
  const int bpr = std::max(1, o.blocks_per_revolution);
  const double drop = o.drop_revolutions;
  const int nb = static_cast<int>(std::floor((t.revolutions - drop + kRevTolerance) * bpr));
  Blocks& B = t.blocks;
  for (Eigen::VectorXd* v :
       {&B.revolution, &B.time_s, &B.aoc_m2, &B.doc_m, &B.fn_N, &B.ft_N, &B.fr_N})
    v->setZero(nb);
  B.samples.setZero(nb);
  t.first_analysed = n;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (t.revolution[i] < drop) continue;
    t.first_analysed = std::min(t.first_analysed, i);
    const int b = static_cast<int>(std::floor((t.revolution[i] - drop) * bpr));
    if (b >= nb) continue;
    B.samples[b] += 1;
    B.revolution[b] += t.revolution[i];
    B.time_s[b] += r.time_s[i];
    B.aoc_m2[b] += t.aoc_m2[i];
    B.doc_m[b] += t.doc_m[i];
    B.fn_N[b] += t.fn_N[i];
    B.ft_N[b] += t.ft_N[i];
    B.fr_N[b] += t.fr_N[i];
  }
  for (int b = 0; b < nb; ++b) {
    if (B.samples[b] < 4)
      throw std::invalid_argument(r.source + ": a regression block holds fewer than 4 samples");
    const double k = 1.0 / B.samples[b];
    for (Eigen::VectorXd* v :
         {&B.revolution, &B.time_s, &B.aoc_m2, &B.doc_m, &B.fn_N, &B.ft_N, &B.fr_N})
      (*v)[b] *= k;
  }

  // DS and SE: slopes of the block-mean forces on the block-mean area of cut. Block means of
  // the smoothed forces are nearly independent between blocks, so the scatter about the line
  // gives honest standard errors (the samples themselves are correlated by the filter).
  t.fn_fit = fit_line(B.aoc_m2, B.fn_N, o.through_origin);
  t.ft_fit = fit_line(B.aoc_m2, B.ft_N, o.through_origin);
  t.t_factor = t_factor(o.confidence, static_cast<double>(t.fn_fit.dof));
  t.drilling_strength_Pa = t.fn_fit.slope;
  t.drilling_strength_se_Pa = t.fn_fit.slope_se;
  t.drilling_strength_ci_Pa = t.t_factor * t.fn_fit.slope_se;
  t.specific_energy_Pa = t.ft_fit.slope;
  t.specific_energy_se_Pa = t.ft_fit.slope_se;
  t.specific_energy_ci_Pa = t.t_factor * t.ft_fit.slope_se;
  // Cov(slope_n, slope_t) = s_nt [(X'X)^-1]_slope with s_nt the residual cross-covariance.
  if (t.fn_fit.dof > 0) {
    double snt = 0, sxx = 0;
    const double xm = o.through_origin ? 0.0 : B.aoc_m2.mean();
    for (int b = 0; b < nb; ++b) {
      const double x = B.aoc_m2[b];
      snt += (B.fn_N[b] - t.fn_fit.at(x)) * (B.ft_N[b] - t.ft_fit.at(x));
      sxx += (x - xm) * (x - xm);
    }
    t.cov_ds_se_Pa2 = snt / static_cast<double>(t.fn_fit.dof) / sxx;
  }
  const double ds = t.drilling_strength_Pa, se = t.specific_energy_Pa;
  t.aggressiveness = se / ds;
  const double rel2 = std::pow(t.specific_energy_se_Pa / se, 2) +
                      std::pow(t.drilling_strength_se_Pa / ds, 2) - 2 * t.cov_ds_se_Pa2 / (ds * se);
  t.aggressiveness_se = std::fabs(t.aggressiveness) * std::sqrt(std::max(0.0, rel2));
  t.aggressiveness_ci = t.t_factor * t.aggressiveness_se;

  // Noise = raw - smoothed over the analysed part.
  const Eigen::Index i0 = t.first_analysed, m = n - i0;
  const double dt_span = r.time_s[n - 1] - r.time_s[i0];
  t.rpm_measured =
      dt_span > 0 ? (r.angle_rad[n - 1] - r.angle_rad[i0]) / dt_span * 60 / (2 * M_PI) : kNaN;
  t.mean_doc_m = t.doc_m.tail(m).mean();
  t.mean_aoc_m2 = t.aoc_m2.tail(m).mean();
  t.mean_fr_N = r.has_radial ? t.fr_N.tail(m).mean() : kNaN;
  struct Ch {
    const char* name;
    const Eigen::VectorXd *raw, *smooth;
  };
  std::vector<Ch> chans{{"fn", &r.fn_N, &t.fn_N}, {"ft", &r.ft_N, &t.ft_N}};
  if (r.has_radial) chans.push_back({"fr", &r.fr_N, &t.fr_N});
  for (const Ch& c : chans) {
    ChannelNoise cn;
    cn.name = c.name;
    const Eigen::VectorXd noise = c.raw->tail(m) - c.smooth->tail(m);
    cn.normality = jarque_bera(noise);
    cn.normal = cn.normality.p_value >= o.normality_alpha;
    cn.psd = welch_psd(noise, r.sample_rate_Hz, o.spectrum_segment);
    cn.tone = spectral_peak(cn.psd, 2 * o.cutoff_Hz, o.tone_alpha, o.tone_min_dB);
    t.all_normal = t.all_normal && cn.normal;
    t.any_tone = t.any_tone || cn.tone.tone;
    t.noise.push_back(std::move(cn));
  }
  return t;
}

RateFit fit_rate(const Eigen::VectorXd& rpm, const Eigen::VectorXd& value,
                 const Eigen::VectorXd& se, double reference_rpm, double confidence) {
  RateFit f;
  f.reference_rpm = reference_rpm;
  const Eigen::Index n = rpm.size();
  if (n < 2) return f;
  bool weighted = se.size() == n;
  for (Eigen::Index i = 0; weighted && i < n; ++i) weighted = std::isfinite(se[i]) && se[i] > 0;
  const Eigen::VectorXd lx = rpm.array().log();
  f.linear = weighted ? fit_line_weighted(rpm, value, se) : fit_line(rpm, value, false);
  f.log = weighted ? fit_line_weighted(lx, value, se) : fit_line(lx, value, false);
  f.linear_slope_ci = f.linear.slope_ci_half(confidence);
  f.log_slope_ci = f.log.slope_ci_half(confidence);
  f.value_ref = f.linear.at(reference_rpm);
  f.value_ref_se = f.linear.at_se(reference_rpm);
  f.relative_slope = f.linear.slope * reference_rpm / f.value_ref;
  return f;
}

Ratio strength_ratio(const TestResult& r) {
  Ratio z;
  z.value = r.drilling_strength_Pa / r.specific_energy_Pa;
  const double rel2 = std::pow(r.drilling_strength_se_Pa / r.drilling_strength_Pa, 2) +
                      std::pow(r.specific_energy_se_Pa / r.specific_energy_Pa, 2) -
                      2 * r.cov_ds_se_Pa2 / (r.drilling_strength_Pa * r.specific_energy_Pa);
  z.se = std::fabs(z.value) * std::sqrt(std::max(0.0, rel2));
  return z;
}

double weighted_mean(const std::vector<double>& value, const std::vector<double>& se) {
  double sw = 0, swx = 0;
  for (std::size_t i = 0; i < value.size(); ++i) {
    const double w = std::isfinite(se[i]) && se[i] > 0 ? 1.0 / (se[i] * se[i]) : 1.0;
    sw += w;
    swx += w * value[i];
  }
  return swx / sw;
}

}  // namespace drillsim::labtest
