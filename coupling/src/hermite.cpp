#include "drillsim/coupling/hermite.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace drillsim::coupling {

namespace {

int sgn(double x) { return (x > 0) - (x < 0); }

// Shape-preserving three-point end slope (Fritsch & Carlson 1980; as in SciPy's pchip).
double monotone_end(double h0, double h1, double d0, double d1) {
  double m = ((2 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
  if (sgn(m) != sgn(d0)) return 0.0;
  if (sgn(d0) != sgn(d1) && std::abs(m) > 3 * std::abs(d0)) m = 3 * d0;
  return m;
}

/// 1-D cell weights of the Hermite basis at x: value weights v (corner 0, 1), slope weights s,
/// and their x-derivatives dv, ds; cell is the index of corner 0.
struct AxisWeights {
  std::size_t cell = 0;
  double v[2] = {0, 0}, s[2] = {0, 0}, dv[2] = {0, 0}, ds[2] = {0, 0};
};

AxisWeights axis_weights(const std::vector<double>& x, double q, EdgeMode lo, EdgeMode hi) {
  AxisWeights w;
  const std::size_t n = x.size();
  if (q < x.front()) {
    w.cell = 0;
    w.v[0] = 1.0;
    if (lo == EdgeMode::Linear) {
      w.s[0] = q - x.front();
      w.ds[0] = 1.0;
    }
    return w;
  }
  if (q > x.back()) {
    w.cell = n - 2;
    w.v[1] = 1.0;
    if (hi == EdgeMode::Linear) {
      w.s[1] = q - x.back();
      w.ds[1] = 1.0;
    }
    return w;
  }
  // Cell i with x_i <= q <= x_{i+1} (the last cell for q = x_{n-1}).
  const auto it = std::upper_bound(x.begin(), x.end(), q);
  std::size_t i = static_cast<std::size_t>(it - x.begin());
  i = i == 0 ? 0 : std::min(i - 1, n - 2);
  w.cell = i;
  const double h = x[i + 1] - x[i];
  const double t = (q - x[i]) / h, t2 = t * t, t3 = t2 * t;
  w.v[0] = 2 * t3 - 3 * t2 + 1;
  w.v[1] = -2 * t3 + 3 * t2;
  w.s[0] = h * (t3 - 2 * t2 + t);
  w.s[1] = h * (t3 - t2);
  w.dv[0] = (6 * t2 - 6 * t) / h;
  w.dv[1] = (-6 * t2 + 6 * t) / h;
  w.ds[0] = 3 * t2 - 4 * t + 1;
  w.ds[1] = 3 * t2 - 2 * t;
  return w;
}

}  // namespace

void node_slopes(const double* x, std::size_t n, const double* f, std::ptrdiff_t fs, double* m,
                 std::ptrdiff_t ms, SlopeRule rule) {
  auto F = [&](std::size_t i) { return f[static_cast<std::ptrdiff_t>(i) * fs]; };
  auto M = [&](std::size_t i) -> double& { return m[static_cast<std::ptrdiff_t>(i) * ms]; };
  if (n < 2) throw std::invalid_argument("node_slopes: need at least 2 nodes");
  if (n == 2) {
    const double d = (F(1) - F(0)) / (x[1] - x[0]);
    M(0) = d;
    M(1) = d;
    return;
  }
  // Secants first (m may alias nothing in f, but compute all inputs before writing).
  std::vector<double> h(n - 1), d(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    h[i] = x[i + 1] - x[i];
    d[i] = (F(i + 1) - F(i)) / h[i];
  }
  if (rule == SlopeRule::FiniteDifference) {
    M(0) = ((2 * h[0] + h[1]) * d[0] - h[0] * d[1]) / (h[0] + h[1]);
    for (std::size_t i = 1; i + 1 < n; ++i)
      M(i) = (h[i] * d[i - 1] + h[i - 1] * d[i]) / (h[i - 1] + h[i]);
    const std::size_t k = n - 2;
    M(n - 1) = ((2 * h[k] + h[k - 1]) * d[k] - h[k] * d[k - 1]) / (h[k] + h[k - 1]);
    return;
  }
  M(0) = monotone_end(h[0], h[1], d[0], d[1]);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (d[i - 1] * d[i] <= 0) {
      M(i) = 0.0;
    } else {
      // Brodlie's weighted harmonic mean: the left secant weighs h_left + 2 h_right.
      const double w1 = 2 * h[i] + h[i - 1], w2 = h[i] + 2 * h[i - 1];
      M(i) = (w1 + w2) / (w1 / d[i - 1] + w2 / d[i]);
    }
  }
  M(n - 1) = monotone_end(h[n - 2], h[n - 3], d[n - 2], d[n - 3]);
}

TensorHermite::TensorHermite(std::vector<std::vector<double>> axes, const std::vector<double>& values, SlopeRule rule)
    : TensorHermite(std::move(axes), std::vector<std::vector<double>>{values}, rule) {}

TensorHermite::TensorHermite(std::vector<std::vector<double>> axes, const std::vector<std::vector<double>>& fields,
                             SlopeRule rule)
    : axes_(std::move(axes)), nf_(static_cast<int>(fields.size())) {
  const int k = dims();
  if (k < 1 || k > kMaxDims) throw std::invalid_argument("TensorHermite: 1 to 3 axes");
  if (nf_ < 1) throw std::invalid_argument("TensorHermite: no field");
  std::size_t total = 1;
  for (int a = 0; a < k; ++a) {
    const auto& x = axes_[a];
    if (x.size() < 2) throw std::invalid_argument("TensorHermite: axis " + std::to_string(a) + " needs >= 2 nodes");
    for (std::size_t i = 0; i + 1 < x.size(); ++i)
      if (!(x[i + 1] > x[i])) throw std::invalid_argument("TensorHermite: axis " + std::to_string(a) + " not strictly increasing");
    total *= x.size();
  }
  for (const auto& f : fields)
    if (f.size() != total) throw std::invalid_argument("TensorHermite: values do not match the axes");
  stride_.assign(k, 1);
  for (int a = k - 2; a >= 0; --a) stride_[a] = stride_[a + 1] * axes_[a + 1].size();
  const std::size_t nm = std::size_t{1} << k;
  d_.assign(total * static_cast<std::size_t>(nf_) * nm, 0.0);
  // Gather tables of eval_all: corner bit (k−1−a) is axis a's upper corner; the tensor index
  // has one base-4 digit 2·c_a + m_a per axis, axis 0 most significant.
  corner_off_.assign(nm, 0);
  slot_.assign(nm * nm, 0);
  for (std::size_t corner = 0; corner < nm; ++corner)
    for (std::size_t mask = 0; mask < nm; ++mask) {
      std::size_t off = 0, node = 0;
      for (int a = 0; a < k; ++a) {
        const std::size_t c = (corner >> (k - 1 - a)) & 1, m = (mask >> a) & 1;
        off = off * 4 + 2 * c + m;
        node += c * stride_[a];
      }
      corner_off_[corner] = node;
      slot_[corner * nm + mask] = static_cast<unsigned char>(off);
    }
  // Partial `mask` of field q at node i lives at ((i·nf + q)·nm + mask): lines along axis a
  // have element stride stride_[a]·nf·nm.
  for (int q = 0; q < nf_; ++q) {
    for (std::size_t i = 0; i < total; ++i) d_[(i * nf_ + q) * nm] = fields[q][i];
    for (unsigned mask = 1; mask < nm; ++mask) {
      // Apply the rule along the highest axis in mask to the partial without that axis.
      int a = 0;
      for (int b = 0; b < k; ++b)
        if (mask & (1u << b)) a = b;
      const unsigned src = mask & ~(1u << a);
      const std::size_t n = axes_[a].size(), st = stride_[a];
      const auto es = static_cast<std::ptrdiff_t>(st * static_cast<std::size_t>(nf_) * nm);
      for (std::size_t base = 0; base < total; ++base) {
        if ((base / st) % n != 0) continue;  // one grid line per start node
        const std::size_t o = (base * nf_ + q) * nm;
        node_slopes(axes_[a].data(), n, d_.data() + o + src, es, d_.data() + o + mask, es, rule);
      }
    }
  }
}

void TensorHermite::eval_all(const double* x, const EdgeMode* lo, const EdgeMode* hi, double* f, double* grad) const {
  const int k = dims();
  const std::size_t nm = std::size_t{1} << k;
  // Per axis the combined weights over j = 2·corner + (slope?): W[a][j] and their x-derivatives.
  double W[kMaxDims][4], dW[kMaxDims][4];
  std::size_t base = 0;
  for (int a = 0; a < k; ++a) {
    const AxisWeights w = axis_weights(axes_[a], x[a], lo[a], hi[a]);
    for (int c = 0; c < 2; ++c) {
      W[a][2 * c] = w.v[c];
      W[a][2 * c + 1] = w.s[c];
      dW[a][2 * c] = w.dv[c];
      dW[a][2 * c + 1] = w.ds[c];
    }
    base += w.cell * stride_[a];
  }
  // Contract the cell's (2×2)^k tensor of corner partials axis by axis, last axis first,
  // carrying the value and one partial sum per differentiated axis.
  for (int q = 0; q < nf_; ++q) {
    // T[j_0 … j_{k−1}] with j = 2·c + m, m the partial along that axis.
    double T[64];
    for (std::size_t corner = 0; corner < nm; ++corner) {
      const double* D = d_.data() + ((base + corner_off_[corner]) * nf_ + q) * nm;
      const unsigned char* sl = slot_.data() + corner * nm;
      for (std::size_t mask = 0; mask < nm; ++mask) T[sl[mask]] = D[mask];
    }
    // buf[g]: after contracting the axes ≥ a, g = 0 the value, g = 1 + (b − a) the ∂/∂x_b part.
    // Two buffers used in turn (no copies: this is the hot loop of every map-law evaluation).
    std::size_t len = std::size_t{1} << (2 * k);  // entries of T
    double bufA[kMaxDims + 1][16], bufB[kMaxDims + 1][16];
    const double* src[kMaxDims + 1] = {T, nullptr, nullptr, nullptr};
    double(*dst)[16] = bufA;
    int ng = 1;  // value + derivatives collected so far
    for (int a = k - 1; a >= 0; --a) {
      const std::size_t outlen = len / 4;
      const double w0 = W[a][0], w1 = W[a][1], w2 = W[a][2], w3 = W[a][3];
      const double d0 = dW[a][0], d1 = dW[a][1], d2 = dW[a][2], d3 = dW[a][3];
      for (std::size_t r = 0; r < outlen; ++r) {
        const double* v = src[0] + 4 * r;
        dst[0][r] = w0 * v[0] + w1 * v[1] + w2 * v[2] + w3 * v[3];
        dst[1][r] = d0 * v[0] + d1 * v[1] + d2 * v[2] + d3 * v[3];
      }
      for (int g = 1; g < ng; ++g)
        for (std::size_t r = 0; r < outlen; ++r) {
          const double* v = src[g] + 4 * r;
          dst[g + 1][r] = w0 * v[0] + w1 * v[1] + w2 * v[2] + w3 * v[3];
        }
      // dst[1] is ∂/∂x_a; dst[g+1] carries the earlier (higher) axes.
      ++ng;
      len = outlen;
      for (int g = 0; g < ng; ++g) src[g] = dst[g];
      dst = dst == bufA ? bufB : bufA;
    }
    const double* const* cur = src;
    f[q] = cur[0][0];
    if (grad) {
      // cur[1] = ∂/∂x_0, cur[2] = ∂/∂x_1, … (each contraction pushed the older ones up by one).
      for (int b = 0; b < k; ++b) grad[q * k + b] = cur[1 + b][0];
    }
  }
}

double TensorHermite::eval(const double* x, double* grad, const EdgeMode* lo, const EdgeMode* hi) const {
  if (nf_ == 1) {
    double f;
    eval_all(x, lo, hi, &f, grad);
    return f;
  }
  std::vector<double> f(static_cast<std::size_t>(nf_)), g(static_cast<std::size_t>(nf_ * dims()));
  eval_all(x, lo, hi, f.data(), g.data());
  if (grad)
    for (int a = 0; a < dims(); ++a) grad[a] = g[static_cast<std::size_t>(a)];
  return f[0];
}

double TensorHermite::eval_linear(const double* x, int field) const {
  const int k = dims();
  const std::size_t nm = std::size_t{1} << k;
  std::array<double, kMaxDims> t{};
  std::size_t base = 0;
  for (int a = 0; a < k; ++a) {
    const auto& ax = axes_[a];
    const double q = std::clamp(x[a], ax.front(), ax.back());
    std::size_t i = static_cast<std::size_t>(std::upper_bound(ax.begin(), ax.end(), q) - ax.begin());
    i = i == 0 ? 0 : std::min(i - 1, ax.size() - 2);
    t[a] = (q - ax[i]) / (ax[i + 1] - ax[i]);
    base += i * stride_[a];
  }
  double f = 0.0;
  for (unsigned corner = 0; corner < (1u << k); ++corner) {
    double p = 1.0;
    std::size_t idx = base;
    for (int a = 0; a < k; ++a) {
      const bool up = (corner >> a) & 1;
      p *= up ? t[a] : 1 - t[a];
      if (up) idx += stride_[a];
    }
    f += p * d_[(idx * nf_ + field) * nm];
  }
  return f;
}

}  // namespace drillsim::coupling
