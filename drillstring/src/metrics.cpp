#include "drillsim/drillstring/metrics.hpp"

#include <unsupported/Eigen/FFT>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>

namespace drillsim::ds {

Spectrum amplitude_spectrum(const Eigen::VectorXd& x, double fs) {
  const int n = static_cast<int>(x.size());
  Spectrum s;
  if (n < 4) return s;
  const double mean = x.mean();
  std::vector<double> w(n);
  double wsum = 0;
  for (int i = 0; i < n; ++i) {
    const double h = 0.5 - 0.5 * std::cos(2 * M_PI * i / (n - 1));  // Hann
    w[i] = (x[i] - mean) * h;
    wsum += h;
  }
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> X;
  fft.fwd(X, w);
  const int nf = n / 2 + 1;
  s.frequency_Hz.resize(nf);
  s.amplitude.resize(nf);
  for (int k = 0; k < nf; ++k) {
    s.frequency_Hz[k] = k * fs / n;
    s.amplitude[k] = (k == 0 ? 1.0 : 2.0) * std::abs(X[k]) / wsum;
  }
  return s;
}

double dominant_frequency(const Spectrum& s, double f_min) {
  int best = -1;
  for (int k = 1; k + 1 < s.amplitude.size(); ++k)
    if (s.frequency_Hz[k] >= f_min && (best < 0 || s.amplitude[k] > s.amplitude[best])) best = k;
  if (best < 0) return std::numeric_limits<double>::quiet_NaN();
  // Parabolic interpolation on the log amplitude (Gaussian-like peak of the Hann window).
  const double a = std::log(s.amplitude[best - 1] + 1e-300), b = std::log(s.amplitude[best] + 1e-300),
               c = std::log(s.amplitude[best + 1] + 1e-300);
  const double den = a - 2 * b + c;
  const double p = den != 0 ? 0.5 * (a - c) / den : 0.0;
  const double df = s.frequency_Hz[1] - s.frequency_Hz[0];
  return s.frequency_Hz[best] + p * df;
}

double oscillation_amplitude(const Eigen::VectorXd& x, int i0) {
  if (i0 >= x.size()) return 0.0;
  const Eigen::VectorXd t = x.tail(x.size() - i0);
  return 0.5 * (t.maxCoeff() - t.minCoeff());
}

double stick_fraction(const Eigen::VectorXd& omega, double thr, int i0) {
  int c = 0, n = 0;
  for (int i = i0; i < omega.size(); ++i, ++n)
    if (std::abs(omega[i]) < thr) ++c;
  return n > 0 ? static_cast<double>(c) / n : 0.0;
}

double envelope_growth_rate(const Eigen::VectorXd& t, const Eigen::VectorXd& x, double t0, double t1,
                            double mean, double window_s) {
  std::vector<double> tp, lp;
  if (window_s > 0) {
    double lo = 0, hi = 0, tw = t0, ts = 0;
    long n = 0;
    for (int i = 0; i < x.size(); ++i) {
      if (t[i] < t0) continue;
      if (t[i] > t1) break;
      if (t[i] >= tw + window_s) {
        if (n > 2 && hi > lo) { tp.push_back(ts / static_cast<double>(n)); lp.push_back(std::log(0.5 * (hi - lo))); }
        tw += window_s * std::floor((t[i] - tw) / window_s);
        n = 0;
      }
      if (n == 0) { lo = hi = x[i]; ts = 0; }
      lo = std::min(lo, x[i]);
      hi = std::max(hi, x[i]);
      ts += t[i];
      ++n;
    }
    if (n > 2 && hi > lo && t1 - tw >= 0.999 * window_s) { tp.push_back(ts / static_cast<double>(n)); lp.push_back(std::log(0.5 * (hi - lo))); }
  }
  for (int i = 1; window_s <= 0 && i + 1 < x.size(); ++i) {
    if (t[i] < t0 || t[i] > t1) continue;
    const double a = std::abs(x[i - 1] - mean), b = std::abs(x[i] - mean), c = std::abs(x[i + 1] - mean);
    if (b > a && b >= c && b > 0) {
      // Refine the peak by a parabola through the three samples.
      const double den = a - 2 * b + c;
      const double p = den != 0 ? 0.5 * (a - c) / den : 0.0;
      tp.push_back(t[i] + p * (t[i + 1] - t[i]));
      lp.push_back(std::log(b - 0.25 * (a - c) * p));
    }
  }
  const int n = static_cast<int>(tp.size());
  if (n < 4) return std::numeric_limits<double>::quiet_NaN();
  double st = 0, sl = 0, stt = 0, stl = 0;
  for (int i = 0; i < n; ++i) { st += tp[i]; sl += lp[i]; stt += tp[i] * tp[i]; stl += tp[i] * lp[i]; }
  return (n * stl - st * sl) / (n * stt - st * st);
}

Eigen::VectorXd demodulated_envelope(const Eigen::VectorXd& x, double fs, double f, double mean, int window) {
  const Eigen::Index n = x.size();
  Eigen::VectorXd a = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
  if (window < 1 || window > n) return a;
  // z_k = (x_k − mean) e^{−iωt_k}; running sums in long double keep the moving average exact
  // enough over 10^6 samples.
  std::vector<std::complex<long double>> cum(static_cast<std::size_t>(n) + 1, 0.0L);
  const double w = 2 * M_PI * f / fs;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double ph = std::fmod(w * static_cast<double>(k), 2 * M_PI);
    const std::complex<long double> z(static_cast<long double>((x[k] - mean) * std::cos(ph)),
                                      static_cast<long double>(-(x[k] - mean) * std::sin(ph)));
    cum[static_cast<std::size_t>(k) + 1] = cum[static_cast<std::size_t>(k)] + z;
  }
  const Eigen::Index h = window / 2;
  for (Eigen::Index k = h; k + (window - h) <= n; ++k) {
    const std::complex<long double> s =
        cum[static_cast<std::size_t>(k - h + window)] - cum[static_cast<std::size_t>(k - h)];
    a[k] = 2.0 * static_cast<double>(std::abs(s)) / window;
  }
  return a;
}

double log_slope(const Eigen::VectorXd& t, const Eigen::VectorXd& a, double t0, double t1) {
  double st = 0, sl = 0, stt = 0, stl = 0;
  long n = 0;
  for (Eigen::Index i = 0; i < t.size() && i < a.size(); ++i) {
    if (t[i] < t0 || t[i] > t1 || !(a[i] > 0) || !std::isfinite(a[i])) continue;
    const double u = t[i] - t0, l = std::log(a[i]);  // shifted time: better conditioning
    st += u; sl += l; stt += u * u; stl += u * l;
    ++n;
  }
  if (n < 4) return std::numeric_limits<double>::quiet_NaN();
  const double dn = static_cast<double>(n);
  const double den = dn * stt - st * st;
  return den > 0 ? (dn * stl - st * sl) / den : std::numeric_limits<double>::quiet_NaN();
}

SpeedMetrics speed_metrics(const Eigen::VectorXd& t, const Eigen::VectorXd& omega, double fs, double t_start,
                           double stick_threshold) {
  SpeedMetrics m;
  while (m.first < t.size() && t[m.first] < t_start) ++m.first;
  m.spectrum = amplitude_spectrum(omega.tail(omega.size() - m.first), fs);
  m.dominant_frequency_Hz = dominant_frequency(m.spectrum, 0.0);
  m.amplitude_rad_s = oscillation_amplitude(omega, m.first);
  m.stick_fraction = stick_fraction(omega, stick_threshold, m.first);
  return m;
}

GrowthFit fit_growth_rate(const Eigen::VectorXd& t, const Eigen::VectorXd& omega, double fs, double f,
                          double predicted_rate, double omega_ref, const GrowthFitOptions& o) {
  GrowthFit g;
  if (!(f > 0 && std::isfinite(f))) return g;
  const double rate = std::abs(predicted_rate) > 0 ? std::abs(predicted_rate) : 1e-9;
  g.periods = static_cast<int>(std::clamp(std::floor(f / rate), 2.0, 10.0));
  const int window = static_cast<int>(std::lround(g.periods * fs / f));
  if (window < 2 || 2 * window > omega.size()) return g;
  const Eigen::VectorXd env = demodulated_envelope(omega, fs, f, omega_ref, window);
  g.start_s = o.start_s >= 0 ? o.start_s : window / fs;
  g.end_s = t.size() ? t[t.size() - 1] : 0.0;
  if (o.end_s >= 0) {
    g.end_s = o.end_s;
  } else if (o.unstable) {
    // The limit-cycle amplitude is known only when the envelope peaked before the end.
    double emax = 0;
    Eigen::Index imax = 0, ilast = 0;
    for (Eigen::Index i = 0; i < env.size(); ++i)
      if (std::isfinite(env[i])) {
        ilast = i;
        if (env[i] > emax) { emax = env[i]; imax = i; }
      }
    const double level = imax < ilast - window ? std::min(0.3 * emax, 0.05 * omega_ref) : 0.05 * omega_ref;
    for (Eigen::Index i = 0; i < env.size(); ++i)
      if (t[i] > g.start_s && std::isfinite(env[i]) && env[i] >= level) { g.end_s = t[i]; break; }
  }
  g.rate_1_s = log_slope(t, env, g.start_s, g.end_s);
  return g;
}

}  // namespace drillsim::ds
