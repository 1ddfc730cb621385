#pragma once
// Time-series metrics of drill-string runs: dominant frequency (FFT), oscillation amplitude,
// stick fraction and the exponential growth rate of an oscillation envelope.
#include <Eigen/Dense>

#include <cmath>

#include <vector>

namespace drillsim::ds {

struct Spectrum {
  Eigen::VectorXd frequency_Hz;
  Eigen::VectorXd amplitude;  ///< single-sided amplitude spectrum (same unit as the signal)
};

/// One-sided amplitude spectrum of a uniformly sampled signal (mean removed, Hann window,
/// amplitude-corrected so a pure tone of amplitude A reads ≈ A).
Spectrum amplitude_spectrum(const Eigen::VectorXd& x, double sample_rate_Hz);

/// Frequency of the largest spectral peak above f_min, refined by parabolic interpolation.
double dominant_frequency(const Spectrum& s, double f_min_Hz = 0.0);

/// Half the peak-to-peak range of x over [i0, end): the oscillation amplitude.
double oscillation_amplitude(const Eigen::VectorXd& x, int i0 = 0);

/// Fraction of samples with |ω| below the threshold.
double stick_fraction(const Eigen::VectorXd& omega, double threshold_rad_s, int i0 = 0);

/// Growth rate σ of an oscillation x(t) ≈ A e^{σt} cos(ωt + ϕ) over [t0, t1]: least-squares slope
/// of log amplitude. window_s = 0: amplitudes are the local peaks of |x − mean|. window_s > 0:
/// amplitudes are half the peak-to-peak range in consecutive windows of that length (a few
/// periods), which ignores a slowly drifting mean and the beating of close modes.
/// Returns NaN when fewer than 4 amplitudes lie in the window.
double envelope_growth_rate(const Eigen::VectorXd& t, const Eigen::VectorXd& x, double t0,
                            double t1, double mean = 0.0, double window_s = 0.0);

/// Amplitude envelope of the oscillation of x at frequency f_Hz by complex demodulation:
/// a(t) = 2 |⟨(x − mean) e^{−i2πft}⟩| with ⟨⟩ a centred moving average over `window` samples
/// (a whole number of periods rejects the image at 2f and averages out other frequencies).
/// Uniform sampling; NaN within half a window of either end.
Eigen::VectorXd demodulated_envelope(const Eigen::VectorXd& x, double sample_rate_Hz, double f_Hz,
                                     double mean, int window);

/// Least-squares slope of log a(t) over t in [t0, t1] (finite, positive a only); NaN with fewer
/// than 4 such samples.
double log_slope(const Eigen::VectorXd& t, const Eigen::VectorXd& a, double t0, double t1);

/// The bit-speed metrics of a time run over its metrics window [t_start, end): the spectrum of
/// the window (amplitude_spectrum), its dominant frequency, the oscillation amplitude and the
/// stick fraction below stick_threshold_rad_s.
struct SpeedMetrics {
  int first = 0;  ///< index of the first sample in the window
  Spectrum spectrum;
  double dominant_frequency_Hz = 0.0, amplitude_rad_s = 0.0, stick_fraction = 0.0;
};
SpeedMetrics speed_metrics(const Eigen::VectorXd& t, const Eigen::VectorXd& omega, double sample_rate_Hz,
                           double t_start, double stick_threshold_rad_s);

/// Growth rate of the oscillation of ω(t) at f_Hz about omega_ref (docs/STRING_NUMERICS.md):
/// the envelope by complex demodulation over a whole number of periods (2..10, fewer when
/// the predicted rate is fast so that the window stays within ~1/σ), its log slope fitted from
/// one window after t = 0 (the kick's transient) until the oscillation leaves the linear regime
/// (first envelope sample ≥ 30 % of a peak envelope reached before the end, or ≥ 5 % of
/// omega_ref) when the point is predicted unstable, else to the end of the run.
struct GrowthFitOptions {
  double start_s = -1;    ///< start of the fit window (< 0: one demodulation window)
  double end_s = -1;      ///< end of the fit window (< 0: as above)
  bool unstable = false;  ///< predicted unstable: the window ends where the growth saturates
};
struct GrowthFit {
  double rate_1_s = std::nan(""), start_s = std::nan(""), end_s = std::nan("");
  int periods = 0;  ///< periods of the demodulation window (0: no fit)
};
GrowthFit fit_growth_rate(const Eigen::VectorXd& t, const Eigen::VectorXd& omega, double sample_rate_Hz, double f_Hz,
                          double predicted_rate_1_s, double omega_ref, const GrowthFitOptions& o);

}  // namespace drillsim::ds
