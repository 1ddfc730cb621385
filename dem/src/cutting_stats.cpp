// Means with autocorrelation-aware errors, steady-window detection, chips (cutting_stats.hpp).
#include "drillsim/dem/cutting_stats.hpp"

#include "drillsim/dem/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include <boost/math/distributions/students_t.hpp>

namespace drillsim::dem {

namespace {
double mean_of(std::span<const double> x) {
  double s = 0.0;
  for (double v : x) s += v;
  return x.empty() ? 0.0 : s / static_cast<double>(x.size());
}

// Lag-1 autocorrelation of y.
double lag1(const std::vector<double>& y) {
  const std::size_t b = y.size();
  if (b < 3) return 0.0;
  double m = 0.0;
  for (double v : y) m += v;
  m /= static_cast<double>(b);
  double c0 = 0.0, c1 = 0.0;
  for (std::size_t k = 0; k < b; ++k) c0 += (y[k] - m) * (y[k] - m);
  for (std::size_t k = 0; k + 1 < b; ++k) c1 += (y[k] - m) * (y[k + 1] - m);
  return c0 > 0.0 ? c1 / c0 : 0.0;
}
}  // namespace

MeanEstimate estimate_mean(std::span<const double> x) {
  MeanEstimate e;
  const std::size_t n = x.size();
  e.n = n;
  e.mean = mean_of(x);
  if (n < 2) {
    e.se = e.se_batch = e.se_iat = std::numeric_limits<double>::quiet_NaN();
    return e;
  }
  double c0 = 0.0;
  for (double v : x) c0 += (v - e.mean) * (v - e.mean);
  c0 /= static_cast<double>(n);
  e.std_dev = std::sqrt(c0 * static_cast<double>(n) / static_cast<double>(n - 1));
  if (c0 == 0.0) {
    e.batches = n;
    e.batch_size = 1;
    e.n_eff = static_cast<double>(n);
    e.batches_converged = true;
    return e;
  }
  // Integrated autocorrelation time with Sokal's automatic window (c = 5).
  // Lags are capped (O(n·M) work); a series that needs more is far from stationary anyway and
  // the batch estimate (not converged then) shows it.
  double tau = 0.5;
  std::size_t M = 0;
  const std::size_t max_lag = std::min<std::size_t>(n / 2, 20000);
  for (std::size_t k = 1; k < max_lag; ++k) {
    double ck = 0.0;
    for (std::size_t i = 0; i + k < n; ++i) ck += (x[i] - e.mean) * (x[i + k] - e.mean);
    tau += ck / static_cast<double>(n) / c0;
    M = k;
    if (static_cast<double>(k) >= 5.0 * tau) break;
  }
  (void)M;
  e.tau_int = std::max(tau, 0.5);
  e.n_eff = static_cast<double>(n) / (2.0 * e.tau_int);
  e.se_iat = std::sqrt(c0 * 2.0 * e.tau_int / static_cast<double>(n));
  // Batch means, batch size doubled until the batch means are uncorrelated.
  std::vector<double> bm;
  std::size_t m = 1, best_m = 1;
  for (;; m *= 2) {
    const std::size_t b = n / m;
    if (b < 10) break;
    bm.assign(b, 0.0);
    for (std::size_t j = 0; j < b; ++j) {
      double s = 0.0;
      for (std::size_t i = 0; i < m; ++i) s += x[j * m + i];
      bm[j] = s / static_cast<double>(m);
    }
    best_m = m;
    if (lag1(bm) < 0.1) {
      e.batches_converged = true;
      break;
    }
  }
  const std::size_t b = n / best_m;
  double bmean = 0.0, bvar = 0.0;
  bm.assign(b, 0.0);
  for (std::size_t j = 0; j < b; ++j) {
    double s = 0.0;
    for (std::size_t i = 0; i < best_m; ++i) s += x[j * best_m + i];
    bm[j] = s / static_cast<double>(best_m);
    bmean += bm[j];
  }
  bmean /= static_cast<double>(b);
  for (double v : bm) bvar += (v - bmean) * (v - bmean);
  bvar /= static_cast<double>(b - 1);
  e.batches = b;
  e.batch_size = best_m;
  e.se_batch = std::sqrt(bvar / static_cast<double>(b));
  e.se = std::max(e.se_batch, e.se_iat);
  return e;
}

double mean_error_correlation(std::span<const double> a, std::span<const double> b, std::size_t m) {
  if (a.size() != b.size()) throw ParameterError("correlated series length", static_cast<double>(b.size()), "= " + std::to_string(a.size()));
  m = std::max<std::size_t>(1, m);
  const std::size_t nb = a.size() / m;
  if (nb < 3) return 0.0;
  std::vector<double> x(nb, 0.0), y(nb, 0.0);
  for (std::size_t j = 0; j < nb; ++j) {
    for (std::size_t i = 0; i < m; ++i) {
      x[j] += a[j * m + i];
      y[j] += b[j * m + i];
    }
  }
  const double mx = mean_of(x), my = mean_of(y);
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t j = 0; j < nb; ++j) {
    sxy += (x[j] - mx) * (y[j] - my);
    sxx += (x[j] - mx) * (x[j] - mx);
    syy += (y[j] - my) * (y[j] - my);
  }
  return sxx > 0 && syy > 0 ? std::clamp(sxy / std::sqrt(sxx * syy), -1.0, 1.0) : 0.0;
}

MeanEstimate estimate_ratio(std::span<const double> a, std::span<const double> b) {
  if (a.size() != b.size()) throw ParameterError("ratio series length", static_cast<double>(b.size()), "= " + std::to_string(a.size()));
  const double ma = mean_of(a), mb = mean_of(b);
  const double r = ma / mb;
  std::vector<double> z(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) z[k] = (a[k] - r * b[k]) / mb;
  MeanEstimate e = estimate_mean(z);
  e.mean = r;
  // The spread of the ratio itself (for reference), not of the linearised series.
  double s = 0.0;
  std::size_t cnt = 0;
  for (std::size_t k = 0; k < a.size(); ++k)
    if (b[k] != 0.0) {
      s += (a[k] / b[k] - r) * (a[k] / b[k] - r);
      ++cnt;
    }
  e.std_dev = cnt > 1 ? std::sqrt(s / static_cast<double>(cnt - 1)) : 0.0;
  return e;
}

std::size_t mser_truncation(std::span<const double> x, std::size_t batch) {
  if (batch < 1) batch = 1;
  const std::size_t nb = x.size() / batch;
  if (nb < 4) return 0;
  std::vector<double> y(nb);
  for (std::size_t j = 0; j < nb; ++j) {
    double s = 0.0;
    for (std::size_t i = 0; i < batch; ++i) s += x[j * batch + i];
    y[j] = s / static_cast<double>(batch);
  }
  // Suffix sums give every candidate in O(nb).
  std::vector<double> s1(nb + 1, 0.0), s2(nb + 1, 0.0);
  for (std::size_t j = nb; j-- > 0;) {
    s1[j] = s1[j + 1] + y[j];
    s2[j] = s2[j + 1] + y[j] * y[j];
  }
  std::size_t best = 0;
  double best_v = std::numeric_limits<double>::infinity();
  for (std::size_t d = 0; d <= nb / 2; ++d) {
    const double m = static_cast<double>(nb - d);
    const double ss = s2[d] - s1[d] * s1[d] / m;
    const double v = ss / (m * m);
    if (v < best_v) {
      best_v = v;
      best = d;
    }
  }
  return best * batch;
}

const params::Descriptor<SteadyWindowParams>& SteadyWindowParams::descriptor() {
  using P = SteadyWindowParams;
  using M = P::Method;
  const P d0;
  static const params::Descriptor<P> d{
      "steady.",
      {params::enumeration<&P::method>(
           "steady_method", "running_mean",
           std::vector<std::pair<std::string, M>>{{"running_mean", M::RunningMean}, {"mser", M::Mser}, {"skip", M::Skip}},
           "steady-window detection after the skip (see dem/cutting_stats.hpp)")
           .named("method"),
       params::real<&P::skip_depths>("steady_skip_depths", "-", d0.skip_depths, 0, 1e3, "transient skipped, in depths of cut")
           .named("skip_depths"),
       params::real<&P::skip_distance_m>("steady_skip_m", "m", d0.skip_distance_m, 0, 10,
                                         "transient skipped as a travel (> 0 overrides steady_skip_depths)")
           .named("skip_distance_m"),
       params::real<&P::user_start_m>("steady_start_m", "m", d0.user_start_m, -1, 10,
                                      "user window start (travel; both start and end >= 0 override)")
           .named("user_start_m"),
       params::real<&P::user_end_m>("steady_end_m", "m", d0.user_end_m, -1, 10, "user window end (travel)").named("user_end_m"),
       params::integer<&P::min_samples>("steady_min_samples", static_cast<long>(d0.min_samples), 2, 100000000,
                                        "fewer samples in the window: flagged not usable")
           .named("min_samples")}};
  return d;
}

void SteadyWindowParams::validate(const std::string& pre) const {
  check_fields(*this, descriptor(), pre);
  require_non_negative(pre + "skip_depths", skip_depths);
  require_non_negative(pre + "skip_distance_m", skip_distance_m);
  if (user_start_m >= 0.0 || user_end_m >= 0.0) {
    require_non_negative(pre + "user_start_m", user_start_m);
    if (!(user_end_m > user_start_m))
      throw ParameterError(pre + "user_end_m", user_end_m, "> user_start_m = " + std::to_string(user_start_m));
  }
  if (min_samples < 4) throw ParameterError(pre + "min_samples", static_cast<double>(min_samples), ">= 4");
}

SteadyWindow detect_steady_window(std::span<const double> travel, std::span<const double> ft,
                                  std::span<const double> fn, std::span<const double> depth,
                                  std::span<const std::uint32_t> contacts, const SteadyWindowParams& p) {
  p.validate();
  const std::size_t n = travel.size();
  if (ft.size() != n || fn.size() != n || depth.size() != n || contacts.size() != n)
    throw ParameterError("steady window series length", static_cast<double>(ft.size()), "= " + std::to_string(n));
  SteadyWindow w;
  if (p.user()) {
    w.user = true;
    while (w.begin < n && travel[w.begin] < p.user_start_m) ++w.begin;
    w.end = w.begin;
    while (w.end < n && travel[w.end] <= p.user_end_m) ++w.end;
    if (w.end > n) w.end = n;
    if (w.end > w.begin && travel[w.end - 1] < p.user_end_m)
      w.note = "the series ends before the chosen window end";
  } else {
    std::size_t first = 0;
    while (first < n && contacts[first] == 0) ++first;
    if (first == n) {
      w.begin = w.end = n;
      w.note = "the cutter never touched the rock";
      return w;
    }
    const double d = mean_of(depth.subspan(first));
    const double skip = p.skip_distance_m > 0.0 ? p.skip_distance_m : p.skip_depths * d;
    std::size_t b = first;
    while (b < n && travel[b] < travel[first] + skip) ++b;
    w.end = n;
    if (p.method == SteadyWindowParams::Method::Mser && n > b) {
      const std::size_t t1 = mser_truncation(ft.subspan(b), 5), t2 = mser_truncation(fn.subspan(b), 5);
      if (std::max(t1, t2) > 0) w.note = "MSER moved the start by " + std::to_string(std::max(t1, t2)) + " samples";
      b += std::max(t1, t2);
    } else if (p.method == SteadyWindowParams::Method::RunningMean && n > b + 2 * p.min_samples) {
      const std::size_t rest = n - b, stride = std::max<std::size_t>(1, rest / 20), seg = std::max<std::size_t>(p.min_samples / 2, rest / 5);
      bool found = false;
      std::size_t k = b;
      for (; k <= b + rest / 2 && k + seg + p.min_samples / 2 <= n; k += stride) {
        bool ok = true;
        for (auto s : {ft, fn}) {
          const MeanEstimate a = estimate_mean(s.subspan(k, seg)), c = estimate_mean(s.subspan(k + seg));
          ok = ok && std::abs(a.mean - c.mean) <= 2.0 * std::hypot(a.se, c.se);
        }
        if (ok) {
          found = true;
          break;
        }
      }
      if (!found) {
        w.note = "the running mean did not settle within the first half after the skip";
      } else if (k > b) {
        w.note = "the transient test moved the start by " + std::to_string(k - b) + " samples";
        b = k;
      }
    }
    w.begin = std::min(b, n);
  }
  if (w.begin < n) w.start_travel_m = travel[w.begin];
  if (w.end > w.begin) w.end_travel_m = travel[w.end - 1];
  const std::size_t m = w.end > w.begin ? w.end - w.begin : 0;
  w.usable = m >= p.min_samples;
  if (!w.usable) {
    w.note += (w.note.empty() ? "" : "; ") + std::string("only ") + std::to_string(m) + " samples in the window";
    return w;
  }
  const std::size_t h = w.begin + m / 2;
  bool ok = true;
  for (auto s : {ft, fn}) {
    const MeanEstimate a = estimate_mean(s.subspan(w.begin, h - w.begin)), c = estimate_mean(s.subspan(h, w.end - h));
    ok = ok && std::abs(a.mean - c.mean) <= 2.0 * std::hypot(a.se, c.se);
  }
  w.settled = ok;
  if (!ok) w.note += (w.note.empty() ? "" : "; ") + std::string("the two halves of the window differ by more than 2 standard errors");
  return w;
}

MeanEstimate specific_energy(std::span<const double> ft, std::span<const double> depth) {
  std::vector<double> area(depth.begin(), depth.end());
  for (double& a : area) a *= kDepth_m;
  return estimate_ratio(ft, area);
}

MeanEstimate drilling_strength(std::span<const double> fn, std::span<const double> depth) {
  return specific_energy(fn, depth);
}

// ───────────────────────────────────── chips ────────────────────────────────────────

std::vector<std::uint32_t> bond_clusters(std::size_t n, std::span<const std::uint32_t> bi, std::span<const std::uint32_t> bj,
                                         std::span<const std::uint8_t> intact) {
  if (bj.size() != bi.size() || intact.size() != bi.size())
    throw ParameterError("bond list length", static_cast<double>(bj.size()), "= " + std::to_string(bi.size()));
  std::vector<std::uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t a) {
    while (parent[a] != a) {
      parent[a] = parent[parent[a]];
      a = parent[a];
    }
    return a;
  };
  for (std::size_t k = 0; k < bi.size(); ++k) {
    if (!intact[k]) continue;
    if (bi[k] >= n || bj[k] >= n) throw ParameterError("bond particle index", std::max(bi[k], bj[k]), "< " + std::to_string(n));
    std::uint32_t a = find(bi[k]), b = find(bj[k]);
    if (a == b) continue;
    if (b < a) std::swap(a, b);
    parent[b] = a;  // the root is the lowest index
  }
  std::vector<std::uint32_t> label(n);
  for (std::size_t i = 0; i < n; ++i) label[i] = find(static_cast<std::uint32_t>(i));
  return label;
}

ChipStats find_chips(std::size_t n, std::span<const std::uint32_t> bi, std::span<const std::uint32_t> bj,
                     std::span<const std::uint8_t> intact, std::size_t min_particles, std::span<const std::uint8_t> counted,
                     std::span<const std::uint8_t> cut_layer) {
  if (!counted.empty() && counted.size() != n)
    throw ParameterError("chips counted mask size", static_cast<double>(counted.size()), "= " + std::to_string(n) + " or 0");
  if (!cut_layer.empty() && cut_layer.size() != n)
    throw ParameterError("chips cut-layer mask size", static_cast<double>(cut_layer.size()), "= " + std::to_string(n) + " or 0");
  const auto label = bond_clusters(n, bi, bj, intact);
  std::vector<std::size_t> size(n, 0), in_layer(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (counted.empty() || counted[i]) {
      ++size[label[i]];
      if (!cut_layer.empty() && cut_layer[i]) ++in_layer[label[i]];
    }
  std::size_t block = 0;
  for (std::size_t r = 0; r < n; ++r)
    if (size[r] > size[block]) block = r;
  ChipStats s;
  if (n == 0) return s;
  s.block_particles = size[block];
  for (std::size_t r = 0; r < n; ++r) {
    if (r == block || size[r] == 0) continue;
    const std::size_t k = static_cast<std::size_t>(std::floor(std::log2(static_cast<double>(size[r]))));
    if (s.size_histogram.size() <= k) s.size_histogram.resize(k + 1, 0);
    ++s.size_histogram[k];
    if (size[r] >= min_particles && !cut_layer.empty() && 2 * in_layer[r] < size[r]) {
      ++s.fragments;
      s.fragment_particles += size[r];
    } else if (size[r] >= min_particles) {
      ++s.chips;
      s.chip_particles += size[r];
      s.chip_sizes.push_back(size[r]);
    } else {
      ++s.grains;
      s.grain_particles += size[r];
    }
  }
  std::sort(s.chip_sizes.rbegin(), s.chip_sizes.rend());
  return s;
}

namespace {
struct BondLists {
  std::vector<std::uint32_t> i, j;
  std::vector<std::uint8_t> intact;
};
BondLists bond_lists(const Simulation& sim) {
  const auto bonds = sim.bonds();
  BondLists l;
  l.i.reserve(bonds.size());
  l.j.reserve(bonds.size());
  l.intact.reserve(bonds.size());
  for (const auto& b : bonds) {
    l.i.push_back(b.i);
    l.j.push_back(b.j);
    l.intact.push_back(b.intact ? 1 : 0);
  }
  return l;
}
}  // namespace

std::vector<std::uint32_t> bond_clusters(const Simulation& sim) {
  const BondLists l = bond_lists(sim);
  return bond_clusters(sim.size(), l.i, l.j, l.intact);
}

ChipStats find_chips(const Simulation& sim, std::size_t min_particles, std::span<const std::uint8_t> counted,
                     std::span<const std::uint8_t> cut_layer) {
  const BondLists l = bond_lists(sim);
  return find_chips(sim.size(), l.i, l.j, l.intact, min_particles, counted, cut_layer);
}

// ───────────────────────────────── stationarity ─────────────────────────────────────

DriftEstimate estimate_drift(std::span<const double> t, std::span<const double> x, std::size_t batch) {
  DriftEstimate d;
  const std::size_t n = std::min(t.size(), x.size());
  if (n < 4) return d;
  batch = std::max<std::size_t>(1, std::min(batch, n / 8));
  const std::size_t b = n / batch;
  if (b < 3) return d;
  std::vector<double> bt(b), bx(b);
  for (std::size_t k = 0; k < b; ++k) {
    double st = 0, sx = 0;
    for (std::size_t q = k * batch; q < (k + 1) * batch; ++q) {
      st += t[q];
      sx += x[q];
    }
    bt[k] = st / static_cast<double>(batch);
    bx[k] = sx / static_cast<double>(batch);
  }
  double mt = 0, mx = 0;
  for (std::size_t k = 0; k < b; ++k) {
    mt += bt[k];
    mx += bx[k];
  }
  mt /= static_cast<double>(b);
  mx /= static_cast<double>(b);
  double stt = 0, stx = 0;
  for (std::size_t k = 0; k < b; ++k) {
    stt += (bt[k] - mt) * (bt[k] - mt);
    stx += (bt[k] - mt) * (bx[k] - mx);
  }
  if (!(stt > 0)) return d;
  d.slope_per_m = stx / stt;
  double rss = 0;
  for (std::size_t k = 0; k < b; ++k) {
    const double r = bx[k] - mx - d.slope_per_m * (bt[k] - mt);
    rss += r * r;
  }
  d.se_per_m = std::sqrt(rss / static_cast<double>(b - 2) / stt);
  d.z = d.se_per_m > 0 ? d.slope_per_m / d.se_per_m : 0.0;
  d.relative_change = mx != 0 ? d.slope_per_m * (t[n - 1] - t[0]) / mx : 0.0;
  d.batches = b;
  d.z_critical = boost::math::quantile(boost::math::students_t(static_cast<double>(b - 2)), 0.975);
  return d;
}

Stationarity assess_stationarity(std::span<const double> travel, std::span<const double> ft,
                                 std::span<const double> fn, std::size_t stretches) {
  Stationarity s;
  const std::size_t n = std::min({travel.size(), ft.size(), fn.size()});
  if (n < 16) {
    s.note = "fewer than 16 samples in the window: stationarity not judged";
    return s;
  }
  const MeanEstimate eft = estimate_mean(ft.first(n)), efn = estimate_mean(fn.first(n));
  const std::size_t batch = std::max(eft.batch_size, efn.batch_size);
  s.ft = estimate_drift(travel.first(n), ft.first(n), batch);
  s.fn = estimate_drift(travel.first(n), fn.first(n), batch);
  const double ds = (travel[n - 1] - travel[0]) / static_cast<double>(n - 1);
  s.correlation_length_m = 2.0 * std::max(eft.tau_int, efn.tau_int) * ds;
  stretches = std::max<std::size_t>(1, std::min(stretches, n / 8));
  for (std::size_t k = 0; k < stretches; ++k) {
    const std::size_t a = k * n / stretches, e = (k + 1) * n / stretches;
    s.stretch_start_m.push_back(travel[a]);
    s.stretch_end_m.push_back(travel[e - 1]);
    s.stretch_ft.push_back(estimate_mean(ft.subspan(a, e - a)));
    s.stretch_fn.push_back(estimate_mean(fn.subspan(a, e - a)));
  }
  s.evaluated = s.fn.batches >= 3 && s.ft.batches >= 3;
  if (!s.evaluated) {
    s.note = "too few batches to judge the drift";
    return s;
  }
  s.stationary = std::abs(s.fn.z) <= s.fn.z_critical && std::abs(s.ft.z) <= s.ft.z_critical;
  std::ostringstream os;
  if (!s.stationary)
    os << "drift over the steady window beyond its 95 % band (t, " << s.fn.batches - 2 << " dof: |z| > "
       << s.fn.z_critical << "): Fn " << s.fn.relative_change * 100.0 << " % (z " << s.fn.z << "), Ft "
       << s.ft.relative_change * 100.0 << " % (z " << s.ft.z << ")";
  if (!eft.batches_converged || !efn.batches_converged)
    os << (os.tellp() > 0 ? "; " : "") << "batch means still correlated (series short for its correlation length): the drift's SE is low";
  s.note = os.str();
  return s;
}

JoinCrossing join_crossing(std::span<const double> face_x, std::span<const double> ft, std::span<const double> fn,
                           std::span<const double> joins, std::span<const double> other, double half_width) {
  JoinCrossing j;
  j.half_width_m = half_width;
  const std::size_t n = std::min({face_x.size(), ft.size(), fn.size()});
  std::vector<double> fna, fta, cfn, cft;
  auto near_any = [&](double x, std::span<const double> xs) {
    for (double v : xs)
      if (std::abs(x - v) <= half_width) return true;
    return false;
  };
  for (std::size_t k = 0; k < n; ++k)
    if (!near_any(face_x[k], joins) && !near_any(face_x[k], other)) {
      fna.push_back(fn[k]);
      fta.push_back(ft[k]);
    }
  for (double x : joins) {
    double sn = 0, st = 0;
    std::size_t m = 0;
    for (std::size_t k = 0; k < n; ++k)
      if (std::abs(face_x[k] - x) <= half_width) {
        sn += fn[k];
        st += ft[k];
        ++m;
      }
    if (m >= 4) {
      cfn.push_back(sn / static_cast<double>(m));
      cft.push_back(st / static_cast<double>(m));
    }
  }
  j.joins = cfn.size();
  if (cfn.size() < 3 || fna.size() < 16) return j;
  auto crossing_mean = [](const std::vector<double>& v) {
    MeanEstimate e;
    e.n = v.size();
    for (double x : v) e.mean += x / static_cast<double>(v.size());
    double ss = 0;
    for (double x : v) ss += (x - e.mean) * (x - e.mean);
    e.std_dev = std::sqrt(ss / static_cast<double>(v.size() - 1));
    e.se = e.std_dev / std::sqrt(static_cast<double>(v.size()));
    return e;
  };
  j.fn_near = crossing_mean(cfn);
  j.ft_near = crossing_mean(cft);
  j.fn_away = estimate_mean(fna);
  j.ft_away = estimate_mean(fta);
  auto z = [](const MeanEstimate& a, const MeanEstimate& b) {
    const double s = std::hypot(a.se, b.se);
    return s > 0 ? (a.mean - b.mean) / s : 0.0;
  };
  j.z_fn = z(j.fn_near, j.fn_away);
  j.z_ft = z(j.ft_near, j.ft_away);
  j.evaluated = true;
  return j;
}

}  // namespace drillsim::dem
