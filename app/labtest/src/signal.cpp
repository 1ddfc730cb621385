// Butterworth design, zero-phase filtering and the Welch spectrum.
#include "drillsim/labtest/signal.hpp"

#include <unsupported/Eigen/FFT>

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>

namespace drillsim::labtest {

std::vector<Biquad> butterworth_lowpass(int order, double fc, double fs) {
  if (order < 1 || order > 20) throw std::invalid_argument("Butterworth order must be in [1, 20]");
  if (!(fs > 0) || !std::isfinite(fs)) throw std::invalid_argument("sample rate must be > 0");
  if (!(fc > 0 && fc < 0.5 * fs))
    throw std::invalid_argument("cutoff must be in (0, sample_rate / 2)");
  // Bilinear transform s = K (1 - z^-1) / (1 + z^-1), K = 2 fs, with the cutoff pre-warped so
  // that the digital response is -3 dB at fc exactly.
  const double K = 2.0 * fs;
  const double wc = K * std::tan(M_PI * fc / fs);
  std::vector<Biquad> sos;
  for (int k = 0; k < order / 2; ++k) {
    // Analog pole pair wc exp(+-i (pi/2 + pi (2k+1) / (2N))): s^2 + 2 wc sin(phi) s + wc^2.
    const double sphi = std::sin(M_PI * (2 * k + 1) / (2.0 * order));
    const double a0 = K * K + 2 * wc * sphi * K + wc * wc;
    Biquad q;
    q.b0 = wc * wc / a0;
    q.b1 = 2 * q.b0;
    q.b2 = q.b0;
    q.a1 = 2 * (wc * wc - K * K) / a0;
    q.a2 = (K * K - 2 * wc * sphi * K + wc * wc) / a0;
    sos.push_back(q);
  }
  if (order % 2 == 1) {  // real pole -wc: wc / (s + wc)
    const double a0 = K + wc;
    Biquad q;
    q.b0 = wc / a0;
    q.b1 = q.b0;
    q.a1 = (wc - K) / a0;
    sos.push_back(q);
  }
  return sos;
}

double magnitude(const std::vector<Biquad>& sos, double f, double fs) {
  const std::complex<double> z1 = std::polar(1.0, -2 * M_PI * f / fs);  // z^-1
  std::complex<double> H = 1.0;
  for (const Biquad& q : sos)
    H *= (q.b0 + z1 * (q.b1 + z1 * q.b2)) / (1.0 + z1 * (q.a1 + z1 * q.a2));
  return std::abs(H);
}

double settle_samples(int order, double fc, double fs) {
  // The least damped analog pole pair has real part -wc sin(pi / (2N)).
  const double decay = 2 * M_PI * fc * std::sin(M_PI / (2.0 * std::max(order, 1)));
  return 8.0 * fs / decay;
}

namespace {

/// One pass of the cascade (transposed direct form II) in place, starting from the steady
/// state for a constant input x[0] (unit DC gain: each section's input and output equal x[0]).
void run_pass(const std::vector<Biquad>& sos, std::vector<double>& x) {
  if (x.empty()) return;
  for (const Biquad& q : sos) {
    const double c = x.front();
    double z1 = (1.0 - q.b0) * c, z2 = (q.b2 - q.a2) * c;
    for (double& v : x) {
      const double in = v;
      const double y = q.b0 * in + z1;
      z1 = q.b1 * in - q.a1 * y + z2;
      z2 = q.b2 * in - q.a2 * y;
      v = y;
    }
  }
}

}  // namespace

Eigen::VectorXd filtfilt(const std::vector<Biquad>& sos, const Eigen::VectorXd& x, double settle) {
  const Eigen::Index n = x.size();
  if (n < 2) throw std::invalid_argument("filtfilt needs at least 2 samples");
  const Eigen::Index pad =
      std::clamp<Eigen::Index>(static_cast<Eigen::Index>(std::ceil(settle)), 1, n - 1);
  std::vector<double> e(static_cast<std::size_t>(n + 2 * pad));
  for (Eigen::Index i = 0; i < pad; ++i) {
    e[static_cast<std::size_t>(i)] = 2 * x[0] - x[pad - i];
    e[static_cast<std::size_t>(n + pad + i)] = 2 * x[n - 1] - x[n - 2 - i];
  }
  for (Eigen::Index i = 0; i < n; ++i) e[static_cast<std::size_t>(pad + i)] = x[i];
  run_pass(sos, e);
  std::reverse(e.begin(), e.end());
  run_pass(sos, e);
  std::reverse(e.begin(), e.end());
  Eigen::VectorXd y(n);
  for (Eigen::Index i = 0; i < n; ++i) y[i] = e[static_cast<std::size_t>(pad + i)];
  return y;
}

Psd welch_psd(const Eigen::VectorXd& x, double fs, int segment) {
  Psd p;
  const int n = static_cast<int>(x.size());
  if (n < 32) return p;
  // At least 4 half-overlapping segments (n >= 2.5 L) so that the estimate has some averaging.
  int L = std::clamp(segment, 16, n);
  L = std::min(L, std::max(16, static_cast<int>(n / 2.5)));
  const int D = L / 2;
  const int K = 1 + (n - L) / D;
  std::vector<double> w(static_cast<std::size_t>(L));
  double w2 = 0;
  for (int i = 0; i < L; ++i) {
    w[static_cast<std::size_t>(i)] = 0.5 - 0.5 * std::cos(2 * M_PI * i / L);  // periodic Hann
    w2 += w[static_cast<std::size_t>(i)] * w[static_cast<std::size_t>(i)];
  }
  const int nf = L / 2 + 1;
  Eigen::VectorXd acc = Eigen::VectorXd::Zero(nf);
  Eigen::FFT<double> fft;
  std::vector<double> seg(static_cast<std::size_t>(L));
  std::vector<std::complex<double>> X;
  for (int k = 0; k < K; ++k) {
    const int s = k * D;
    const double mean = x.segment(s, L).mean();
    for (int i = 0; i < L; ++i)
      seg[static_cast<std::size_t>(i)] = (x[s + i] - mean) * w[static_cast<std::size_t>(i)];
    fft.fwd(X, seg);
    for (int f = 0; f < nf; ++f) acc[f] += std::norm(X[static_cast<std::size_t>(f)]);
  }
  p.frequency_Hz.resize(nf);
  p.psd.resize(nf);
  for (int f = 0; f < nf; ++f) {
    const bool edge = f == 0 || (L % 2 == 0 && f == L / 2);
    p.frequency_Hz[f] = f * fs / L;
    p.psd[f] = (edge ? 1.0 : 2.0) * acc[f] / (K * fs * w2);
  }
  double rho = 0;  // correlation of the window with itself shifted by D
  for (int i = 0; i + D < L; ++i)
    rho += w[static_cast<std::size_t>(i)] * w[static_cast<std::size_t>(i + D)];
  rho /= w2;
  p.segments = K;
  p.segment = L;
  p.dof = 2.0 * K / (1.0 + 2.0 * (1.0 - 1.0 / K) * rho * rho);
  return p;
}

}  // namespace drillsim::labtest
