#pragma once
// Signal processing for the lab records: the zero-phase low-pass filter that splits a raw force
// into a smoothed part and noise (seed paper §2.2), and the Welch spectrum of the noise.
// GSL has no IIR filter design and Eigen has none either, so the Butterworth design (bilinear
// transform) and the forward-backward pass are written here; the FFT is Eigen's (kissfft).
#include <Eigen/Dense>

#include <vector>

namespace drillsim::labtest {

/// One second-order section, a0 = 1: y = b0 x + b1 x[-1] + b2 x[-2] - a1 y[-1] - a2 y[-2].
struct Biquad {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
};

/// Digital Butterworth low-pass of the given order as second-order sections (a first-order
/// section last for odd orders): analog prototype poles, cutoff pre-warped, bilinear transform.
/// Each section has unit gain at DC; |H(f_c)| = 1/sqrt(2) for the whole cascade.
/// Throws std::invalid_argument unless 1 <= order <= 20 and 0 < cutoff < sample_rate / 2.
std::vector<Biquad> butterworth_lowpass(int order, double cutoff_Hz, double sample_rate_Hz);

/// |H(f)| of a cascade at frequency f (one pass).
double magnitude(const std::vector<Biquad>& sos, double f_Hz, double sample_rate_Hz);

/// Zero-phase filtering: forward pass, backward pass (|H|^2, no delay). The record is extended
/// at both ends by its odd reflection about the end samples (long enough for the slowest pole
/// to settle, at most n - 1 samples) and each pass starts from the steady state of its first
/// input, as in Gustafsson (1996) / MATLAB and SciPy filtfilt, so the ends carry no start-up
/// transient. Needs x.size() >= 2.
Eigen::VectorXd filtfilt(const std::vector<Biquad>& sos, const Eigen::VectorXd& x,
                         double settle_samples);

/// Samples the slowest pole of a Butterworth low-pass needs to decay by e^-8.
double settle_samples(int order, double cutoff_Hz, double sample_rate_Hz);

/// One-sided power spectral density by Welch's method: Hann segments of `segment` samples,
/// 50 % overlap, the segment mean removed, averaged periodograms [unit^2 / Hz].
struct Psd {
  Eigen::VectorXd frequency_Hz, psd;
  int segments = 0;
  int segment = 0;
  /// Equivalent chi-square degrees of freedom of each PSD value for Gaussian noise:
  /// 2K / (1 + 2 (1 - 1/K) rho^2), rho the overlap correlation of the window (Welch 1967).
  double dof = 0;
};
/// segment is reduced to fit the record (at least 4 segments when possible; minimum 16).
/// Returns an empty Psd when x has fewer than 32 samples.
Psd welch_psd(const Eigen::VectorXd& x, double sample_rate_Hz, int segment);

}  // namespace drillsim::labtest
