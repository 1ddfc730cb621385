// Cutting statistics on synthetic signals with known answers: standard error of correlated
// (AR(1)) means, MSER truncation and the steady window, SE/DS from known forces, chips on a
// constructed bond graph.
#include "drillsim/dem/cutting_stats.hpp"

#include "drillsim/dem/random.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

using namespace drillsim::dem;

namespace {
std::vector<double> ar1(std::size_t n, double phi, std::uint64_t seed, double mean = 0.0) {
  Rng r(seed);
  std::vector<double> x(n);
  double v = r.normal() / std::sqrt(1.0 - phi * phi);  // start in the stationary distribution
  for (std::size_t k = 0; k < n; ++k) {
    x[k] = mean + v;
    v = phi * v + r.normal();
  }
  return x;
}
// Standard deviation of the mean of n AR(1) samples with unit innovations (large n).
double ar1_se(std::size_t n, double phi) {
  return std::sqrt(1.0 / (1.0 - phi * phi) * (1.0 + phi) / (1.0 - phi) / static_cast<double>(n));
}
}  // namespace

TEST_CASE("standard error of an AR(1) mean within 20 % of the known value", "[cutting][stats]") {
  for (double phi : {0.0, 0.5, 0.9, 0.98}) {
    const std::size_t n = 200000;
    const auto x = ar1(n, phi, 17 + static_cast<std::uint64_t>(phi * 100));
    const MeanEstimate e = estimate_mean(x);
    const double se = ar1_se(n, phi);
    INFO("phi " << phi << ": se " << e.se << " (batch " << e.se_batch << " with " << e.batches << " x " << e.batch_size
                << ", iat " << e.se_iat << ", tau " << e.tau_int << ") vs known " << se);
    CHECK(std::abs(e.se / se - 1.0) < 0.2);
    CHECK(std::abs(e.se_batch / se - 1.0) < 0.2);
    CHECK(std::abs(e.se_iat / se - 1.0) < 0.2);
    CHECK(std::abs(e.tau_int / ((1 + phi) / (2 * (1 - phi))) - 1.0) < 0.2);
    CHECK(std::abs(e.mean) < 4.0 * se);
    CHECK(e.batches_converged);
  }
}

TEST_CASE("the estimated standard error matches the spread of means over replicas", "[cutting][stats]") {
  // 200 independent AR(1) series (φ = 0.9, n = 5000, τ_int = 9.5): the scatter of their means
  // is the true error; the mean estimated se must agree within 20 % (replica noise ~5 %).
  const std::size_t reps = 200, n = 5000;
  double s1 = 0.0, s2 = 0.0, se = 0.0;
  for (std::size_t r = 0; r < reps; ++r) {
    const MeanEstimate e = estimate_mean(ar1(n, 0.9, 1000 + r));
    s1 += e.mean;
    s2 += e.mean * e.mean;
    se += e.se;
  }
  const double m = s1 / reps, sd = std::sqrt((s2 - reps * m * m) / (reps - 1));
  se /= reps;
  INFO("scatter of means " << sd << ", mean estimated se " << se << ", asymptotic " << ar1_se(n, 0.9));
  CHECK(std::abs(se / sd - 1.0) < 0.2);
  // σ/√n would understate it by √(2τ) ≈ 4.4.
  CHECK(sd > 3.0 * std::sqrt(1.0 / (1 - 0.81) / n));
}

TEST_CASE("ratio estimate keeps the correlation of numerator and denominator", "[cutting][stats]") {
  // a = 2 b exactly: the ratio has no error at all even though both series are noisy.
  auto b = ar1(10000, 0.8, 5, 10.0);
  std::vector<double> a(b.size());
  for (std::size_t k = 0; k < b.size(); ++k) a[k] = 2.0 * b[k];
  const MeanEstimate r = estimate_ratio(a, b);
  CHECK(r.mean == Approx(2.0).epsilon(1e-12));
  CHECK(r.se < 1e-12);
}

TEST_CASE("specific energy and drilling strength from known forces", "[cutting][stats]") {
  // Constant DOC 1.5 mm, Ft = 300 kN/m, Fn = 600 kN/m → SE = 200 MPa, DS = 400 MPa (t = 1 m).
  const std::size_t n = 400;
  std::vector<double> d(n, 1.5e-3), ft(n, 3e5), fn(n, 6e5);
  CHECK(specific_energy(ft, d).mean == Approx(2e8).epsilon(1e-12));
  CHECK(drilling_strength(fn, d).mean == Approx(4e8).epsilon(1e-12));
  CHECK(specific_energy(ft, d).se == Approx(0.0).margin(1e-6));
  // Noisy Ft at constant d: the SE error is the Ft error over d.
  const auto noise = ar1(n * 50, 0.7, 9);
  std::vector<double> d2(noise.size(), 1.5e-3), ft2(noise.size());
  for (std::size_t k = 0; k < noise.size(); ++k) ft2[k] = 3e5 + 3e4 * noise[k];
  const MeanEstimate f = estimate_mean(ft2), se = specific_energy(ft2, d2);
  CHECK(se.mean == Approx(f.mean / 1.5e-3).epsilon(1e-12));
  CHECK(se.se == Approx(f.se / 1.5e-3).epsilon(1e-9));
  // Varying depth (constant force runs): Ft proportional to d gives the exact SE, no error.
  std::vector<double> d3(n), ft3(n);
  for (std::size_t k = 0; k < n; ++k) {
    d3[k] = 1e-3 * (1.0 + 0.3 * std::sin(0.1 * static_cast<double>(k)));
    ft3[k] = 2.5e8 * d3[k];
  }
  CHECK(specific_energy(ft3, d3).mean == Approx(2.5e8).epsilon(1e-12));
  CHECK(specific_energy(ft3, d3).se < 1e-3);
}

TEST_CASE("MSER truncation and steady-window detection on a signal with a transient", "[cutting][stats]") {
  // 100 samples before contact (zero force), a 300-sample exponential transient, then steady
  // noise about (Ft, Fn) = (3e5, 5e5); travel 10 µm per sample, depth 1 mm.
  const std::size_t n0 = 100, nt = 300, n = 3000;
  const auto e1 = ar1(n, 0.6, 21), e2 = ar1(n, 0.6, 22);
  std::vector<double> travel(n), ft(n), fn(n), depth(n, 1e-3);
  std::vector<std::uint32_t> contacts(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    travel[k] = static_cast<double>(k + 1) / 1e5;  // exact decimal steps (10 mm at k = 999)
    if (k < n0) continue;
    contacts[k] = 3;
    const double tr = std::exp(-static_cast<double>(k - n0) / 60.0);
    ft[k] = 3e5 * (1.0 + 1.5 * tr) + 2e4 * e1[k];
    fn[k] = 5e5 * (1.0 + 2.0 * tr) + 3e4 * e2[k];
  }
  CHECK(mser_truncation(std::span<const double>(ft).subspan(n0), 5) > 100u);
  for (auto method : {SteadyWindowParams::Method::RunningMean, SteadyWindowParams::Method::Mser}) {
    SteadyWindowParams p;  // skip 2 DOC = 2 mm = 200 samples after contact, then the method
    p.method = method;
    const SteadyWindow w = detect_steady_window(travel, ft, fn, depth, contacts, p);
    INFO("window " << w.begin << " - " << w.end << " " << w.note);
    CHECK(w.usable);
    CHECK(w.begin >= n0 + 200);
    CHECK(w.begin <= n0 + nt + 200);
    CHECK(w.end == n);
    CHECK(w.settled);
    const MeanEstimate f = estimate_mean(std::span<const double>(ft).subspan(w.begin, w.end - w.begin));
    CHECK(std::abs(f.mean - 3e5) < 4.0 * f.se + 0.01 * 3e5);
  }
  // A slow transient that outlasts the skip (e-folding 300 samples) moves the start later.
  {
    std::vector<double> slow = ft;
    for (std::size_t k = n0; k < n; ++k) slow[k] += 3e5 * std::exp(-static_cast<double>(k - n0) / 300.0);
    const SteadyWindow w = detect_steady_window(travel, slow, fn, depth, contacts, SteadyWindowParams{});
    INFO(w.note);
    CHECK(w.begin > n0 + 400);
  }
  // A single burst in steady noise does not move the start (unlike MSER, which may).
  {
    std::vector<double> burst = ft;
    for (std::size_t k = 2000; k < 2100; ++k) burst[k] += 2e5;
    const SteadyWindow w = detect_steady_window(travel, burst, fn, depth, contacts, SteadyWindowParams{});
    CHECK(w.begin < n0 + nt + 200);
  }
  SteadyWindowParams p;
  // A user window by travel.
  p.user_start_m = 10e-3;
  p.user_end_m = 20e-3;
  const SteadyWindow u = detect_steady_window(travel, ft, fn, depth, contacts, p);
  CHECK(u.user);
  CHECK(u.begin == 999u);  // travel[999] = 10 mm
  CHECK(u.end == 2000u);   // travel[1999] = 20 mm is the last one inside
  // A drift inside the window is flagged as not settled.
  std::vector<double> drift = ft;
  for (std::size_t k = 0; k < n; ++k) drift[k] += 1e2 * static_cast<double>(k);
  p = SteadyWindowParams{};
  p.method = SteadyWindowParams::Method::Skip;
  CHECK_FALSE(detect_steady_window(travel, drift, fn, depth, contacts, p).settled);
}

TEST_CASE("chips: separated bonded clusters counted and sized, grains apart", "[cutting][chips]") {
  // 0–19: the block (a bonded chain); 20–24 and 25–27: two chips; 28: a grain; 29–30: a grain
  // pair; 31: never bonded (excluded by the mask). Broken bonds do not join clusters.
  std::vector<std::uint32_t> bi, bj;
  std::vector<std::uint8_t> in;
  auto bond = [&](std::uint32_t a, std::uint32_t b, bool intact = true) {
    bi.push_back(a);
    bj.push_back(b);
    in.push_back(intact ? 1 : 0);
  };
  for (std::uint32_t k = 0; k < 19; ++k) bond(k, k + 1);
  for (std::uint32_t k = 20; k < 24; ++k) bond(k, k + 1);
  bond(20, 22);  // a loop inside the chip
  bond(25, 26);
  bond(27, 26);
  bond(19, 20, false);  // the chip's broken bond to the block
  bond(24, 25, false);
  bond(27, 28, false);
  bond(29, 30);
  bond(28, 29, false);
  const std::size_t n = 32;
  std::vector<std::uint8_t> counted(n, 1);
  counted[31] = 0;
  const auto label = bond_clusters(n, bi, bj, in);
  CHECK(label[19] == 0u);
  CHECK(label[24] == 20u);
  CHECK(label[27] == 25u);
  const ChipStats s = find_chips(n, bi, bj, in, 3, counted);
  CHECK(s.block_particles == 20u);
  CHECK(s.chips == 2u);
  CHECK(s.chip_particles == 8u);
  REQUIRE(s.chip_sizes.size() == 2u);
  CHECK(s.chip_sizes[0] == 5u);
  CHECK(s.chip_sizes[1] == 3u);
  CHECK(s.grains == 2u);
  CHECK(s.grain_particles == 3u);
  // Sizes 5, 3, 1, 2 → histogram bins [1,2): 1, [2,4): 2, [4,8): 1.
  REQUIRE(s.size_histogram.size() == 3u);
  CHECK(s.size_histogram[0] == 1u);
  CHECK(s.size_histogram[1] == 2u);
  CHECK(s.size_histogram[2] == 1u);
  // Without the mask the unbonded particle is one more grain.
  CHECK(find_chips(n, bi, bj, in, 3).grains == 3u);
  // Cut layer: the 5-chip started in it, the 3-chip below it → a fragment of the block.
  std::vector<std::uint8_t> layer(n, 0);
  for (std::size_t i = 20; i < 25; ++i) layer[i] = 1;
  layer[25] = 1;  // one of three: a minority
  const ChipStats f = find_chips(n, bi, bj, in, 3, counted, layer);
  CHECK(f.chips == 1u);
  CHECK(f.chip_particles == 5u);
  CHECK(f.fragments == 1u);
  CHECK(f.fragment_particles == 3u);
  CHECK(f.grains == 2u);
}
