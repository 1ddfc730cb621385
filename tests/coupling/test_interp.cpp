// Force-map interpolation: grid values, polynomial reproduction, measured convergence orders of
// values and first derivatives, C¹ joins, monotonicity, extrapolation modes and range errors.
#include "drillsim/coupling/force_map.hpp"
#include "drillsim/coupling/hermite.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <random>

using namespace drillsim::coupling;
using Catch::Matchers::Contains;

namespace {

using Fn2 = std::function<double(double, double)>;

/// Nodes on [a, b], mildly non-uniform (x = a + (b − a)(u + 0.15 sin(πu)/π·... )) so that the
/// non-uniform slope formulas are exercised.
std::vector<double> nodes(double a, double b, int n, bool stretched = true) {
  std::vector<double> x(n);
  for (int i = 0; i < n; ++i) {
    const double u = static_cast<double>(i) / (n - 1);
    x[i] = a + (b - a) * (stretched ? u + 0.08 * std::sin(M_PI * u) : u);
  }
  return x;
}

TensorHermite make2(const std::vector<double>& x, const std::vector<double>& y, const Fn2& f, SlopeRule r) {
  std::vector<double> v;
  for (double xi : x)
    for (double yj : y) v.push_back(f(xi, yj));
  return TensorHermite({x, y}, v, r);
}

const EdgeMode kLin[3] = {EdgeMode::Linear, EdgeMode::Linear, EdgeMode::Linear};

struct Err {
  double value = 0, dx = 0, dy = 0;
};

/// Max errors of value and gradient on a fixed 97×89 sample of the box.
Err max_error(const TensorHermite& h, const Fn2& f, const Fn2& fx, const Fn2& fy, double x0, double x1, double y0,
              double y1) {
  Err e;
  for (int i = 0; i <= 96; ++i)
    for (int j = 0; j <= 88; ++j) {
      const double p[2] = {x0 + (x1 - x0) * i / 96.0, y0 + (y1 - y0) * j / 88.0};
      double g[2];
      const double v = h.eval(p, g, kLin, kLin);
      e.value = std::max(e.value, std::abs(v - f(p[0], p[1])));
      e.dx = std::max(e.dx, std::abs(g[0] - fx(p[0], p[1])));
      e.dy = std::max(e.dy, std::abs(g[1] - fy(p[0], p[1])));
    }
  return e;
}

}  // namespace

TEST_CASE("interpolation reproduces the grid values (2-D and 3-D, both slope rules)", "[coupling][interp]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  for (SlopeRule r : {SlopeRule::FiniteDifference, SlopeRule::Monotone}) {
    const auto x = nodes(0, 2, 7), y = nodes(0.1, 1, 5), z = nodes(0, 1e-3, 3);
    std::vector<double> v2, v3;
    for (std::size_t i = 0; i < x.size() * y.size(); ++i) v2.push_back(U(rng));
    for (std::size_t i = 0; i < x.size() * y.size() * z.size(); ++i) v3.push_back(U(rng));
    const TensorHermite h2({x, y}, v2, r), h3({x, y, z}, v3, r);
    for (std::size_t i = 0; i < x.size(); ++i)
      for (std::size_t j = 0; j < y.size(); ++j) {
        const double p[2] = {x[i], y[j]};
        CHECK(h2.eval(p, nullptr, kLin, kLin) == Approx(v2[i * y.size() + j]).margin(1e-14));
        for (std::size_t k = 0; k < z.size(); ++k) {
          const double q[3] = {x[i], y[j], z[k]};
          CHECK(h3.eval(q, nullptr, kLin, kLin) == Approx(v3[(i * y.size() + j) * z.size() + k]).margin(1e-14));
        }
      }
  }
}

TEST_CASE("finite-difference slopes reproduce tensor quadratics exactly", "[coupling][interp]") {
  const Fn2 f = [](double x, double y) { return 1 + 2 * x - 3 * y + 0.5 * x * x + x * y - 2 * y * y + 0.7 * x * x * y * y; };
  const Fn2 fx = [](double x, double y) { return 2 + x + y + 1.4 * x * y * y; };
  const Fn2 fy = [](double x, double y) { return -3 + x - 4 * y + 1.4 * x * x * y; };
  const auto x = nodes(0, 2, 5), y = nodes(-1, 1, 4);
  const TensorHermite h = make2(x, y, f, SlopeRule::FiniteDifference);
  const Err e = max_error(h, f, fx, fy, 0, 2, -1, 1);
  // Exact up to rounding (values O(10)): 1e-12.
  CHECK(e.value < 1e-12);
  CHECK(e.dx < 1e-12);
  CHECK(e.dy < 1e-12);
}

TEST_CASE("values converge at O(h^3) and derivatives at O(h^2) on smooth functions", "[coupling][interp]") {
  // Finite-difference slopes on a function with interior extrema; monotone slopes on a smooth
  // strictly monotone function (at extrema they are limited to zero and drop to O(h^2)/O(h)).
  const Fn2 f = [](double x, double y) { return std::sin(2 * x) * std::exp(-y) + std::cos(3 * x * y); };
  const Fn2 fx = [](double x, double y) { return 2 * std::cos(2 * x) * std::exp(-y) - 3 * y * std::sin(3 * x * y); };
  const Fn2 fy = [](double x, double y) { return -std::sin(2 * x) * std::exp(-y) - 3 * x * std::sin(3 * x * y); };
  const Fn2 g = [](double x, double y) { return std::exp(x) * std::pow(1 + y, 1.5) + x * y; };
  const Fn2 gx = [](double x, double y) { return std::exp(x) * std::pow(1 + y, 1.5) + y; };
  const Fn2 gy = [](double x, double y) { return 1.5 * std::exp(x) * std::sqrt(1 + y) + x; };
  for (SlopeRule r : {SlopeRule::FiniteDifference, SlopeRule::Monotone}) {
    const bool fd = r == SlopeRule::FiniteDifference;
    const Fn2 &F = fd ? f : g, &Fx = fd ? fx : gx, &Fy = fd ? fy : gy;
    std::vector<Err> errs;
    for (int n : {9, 17, 33, 65})
      errs.push_back(max_error(make2(nodes(0, 1.5, n), nodes(0.2, 1.2, n), F, r), F, Fx, Fy, 0, 1.5, 0.2, 1.2));
    for (std::size_t k = 1; k < errs.size(); ++k) {
      const double pv = std::log2(errs[k - 1].value / errs[k].value);
      const double px = std::log2(errs[k - 1].dx / errs[k].dx), py = std::log2(errs[k - 1].dy / errs[k].dy);
      INFO((fd ? "fd" : "monotone") << " h/" << (1 << k) << ": value order " << pv << ", d/dx order " << px
                                    << ", d/dy order " << py << " (errors " << errs[k].value << ", " << errs[k].dx
                                    << ", " << errs[k].dy << ")");
      // Theory: 3 for values, 2 for derivatives; tolerance 0.3 on the measured orders.
      CHECK(pv > 2.7);
      CHECK(px > 1.7);
      CHECK(py > 1.7);
    }
  }
}

TEST_CASE("monotone slopes keep monotone data monotone, finite differences overshoot", "[coupling][interp]") {
  const std::vector<double> x{0, 1, 2, 3, 4, 5}, y{0, 1};
  const std::vector<double> step{0, 0, 0, 1, 1, 1};
  std::vector<double> v;
  for (double s : step)
    for (int j = 0; j < 2; ++j) v.push_back(s);
  const TensorHermite mono({x, y}, v, SlopeRule::Monotone), fd({x, y}, v, SlopeRule::FiniteDifference);
  double lo_m = 0, hi_m = 0, lo_f = 0, hi_f = 0, prev = -1;
  bool increasing = true;
  for (int i = 0; i <= 500; ++i) {
    const double p[2] = {5.0 * i / 500, 0.5};
    const double a = mono.eval(p, nullptr, kLin, kLin), b = fd.eval(p, nullptr, kLin, kLin);
    lo_m = std::min(lo_m, a);
    hi_m = std::max(hi_m, a);
    lo_f = std::min(lo_f, b);
    hi_f = std::max(hi_f, b);
    increasing = increasing && a >= prev - 1e-15;
    prev = a;
  }
  CHECK(increasing);
  CHECK(lo_m >= -1e-15);
  CHECK(hi_m <= 1 + 1e-15);
  CHECK((lo_f < -1e-3 || hi_f > 1 + 1e-3));  // the linear rule rings at the step
}

TEST_CASE("the interpolant is C1 across cell faces", "[coupling][interp]") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1, 1);
  const auto x = nodes(0, 1, 6), y = nodes(0, 1, 5);
  std::vector<double> v;
  for (std::size_t i = 0; i < x.size() * y.size(); ++i) v.push_back(U(rng));
  for (SlopeRule r : {SlopeRule::FiniteDifference, SlopeRule::Monotone}) {
    const TensorHermite h({x, y}, v, r);
    const double e = 1e-9;
    for (std::size_t i = 1; i + 1 < x.size(); ++i)
      for (double yq : {0.13, 0.52, 0.91}) {
        const double a[2] = {x[i] - e, yq}, b[2] = {x[i] + e, yq};
        double ga[2], gb[2];
        const double fa = h.eval(a, ga, kLin, kLin), fb = h.eval(b, gb, kLin, kLin);
        // Jumps across the face of order e × (second derivative ~ 1e2): below 1e-6.
        CHECK(std::abs(fa - fb) < 1e-6);
        CHECK(std::abs(ga[0] - gb[0]) < 1e-6);
        CHECK(std::abs(ga[1] - gb[1]) < 1e-6);
      }
  }
}

namespace {
ForceMapData linear_map() {
  // Ft = 1e8 d + 10 v, Fn = 8e7 d (1 + v): bilinear, reproduced exactly.
  ForceMapData m;
  m.speed_m_s = {0.1, 0.5, 1.0, 2.0};
  m.doc_m = {0.5e-3, 1e-3, 2e-3};
  for (double v : m.speed_m_s)
    for (double d : m.doc_m) {
      m.ft_N_m.push_back(1e8 * d + 10 * v);
      m.fn_N_m.push_back(8e7 * d * (1 + v));
      m.ft_se_N_m.push_back(100.0);
      m.fn_se_N_m.push_back(200.0);
    }
  return m;
}
}  // namespace

TEST_CASE("force map: range errors name the point and the range, extrapolation modes", "[coupling][interp]") {
  MapOptions o;
  o.label = "test.h5";
  const ForceMap strict(linear_map(), o);
  CHECK(strict.at(1.5, 1.5e-3, 0).ft_N_m == Approx(1e8 * 1.5e-3 + 15).epsilon(1e-13));
  CHECK(strict.at(1.5, 1.5e-3, 0).dfn_dv == Approx(8e7 * 1.5e-3).epsilon(1e-12));
  CHECK(strict.at(0.7, 1.1e-3, 0).ft_se_N_m == Approx(100.0));
  CHECK_THROWS_AS(strict.at(2.5, 1e-3, 0), MapRangeError);
  CHECK_THROWS_WITH(strict.at(2.5, 1e-3, 0), Contains("test.h5: cutting speed 2.5 m/s") &&
                                                 Contains("outside the map's range [0.1, 2] m/s") &&
                                                 Contains("high end"));
  CHECK_THROWS_WITH(strict.at(1.0, 0.1e-3, 0), Contains("depth of cut 0.0001 m") && Contains("[0.0005, 0.002] m") &&
                                                   Contains("low end"));
  CHECK_THROWS_WITH(strict.at(NAN, 1e-3, 0), Contains("not a finite number"));

  MapOptions lin = o;
  lin.speed = {Extrapolation::Linear, Extrapolation::Linear};
  lin.doc.high = Extrapolation::Linear;
  const ForceMap L(linear_map(), lin);
  // Linear extrapolation of a bilinear map is exact.
  const CutterForces a = L.at(0.0, 3e-3, 0), b = L.at(3.0, 1e-3, 0);
  CHECK(a.ft_N_m == Approx(3e5).epsilon(1e-12));
  CHECK(a.fn_N_m == Approx(8e7 * 3e-3).epsilon(1e-12));
  CHECK(b.fn_N_m == Approx(8e7 * 1e-3 * 4).epsilon(1e-12));
  CHECK(b.dfn_dd == Approx(8e7 * 4).epsilon(1e-12));
  CHECK(L.static_speed_m_s() == 0.0);

  MapOptions cl = o;
  cl.speed = {Extrapolation::Clamp, Extrapolation::Clamp};
  const ForceMap C(linear_map(), cl);
  const CutterForces c = C.at(0.0, 1e-3, 0);
  CHECK(c.ft_N_m == Approx(1e8 * 1e-3 + 1).epsilon(1e-12));  // value at v = 0.1
  CHECK(c.dft_dv == 0.0);
  CHECK(c.dft_dd == Approx(1e8).epsilon(1e-12));

  MapOptions orig = o;
  orig.doc.low = Extrapolation::Origin;
  const ForceMap Og(linear_map(), orig);
  CHECK(Og.at(1.0, 0.0, 0).ft_N_m == Approx(0.0).margin(1e-9));
  CHECK(Og.at(1.0, 0.25e-3, 0).fn_N_m > 0);
  CHECK(Og.doc_range().lo == 0.0);
  CHECK_THROWS_AS(Og.at(1.0, -1e-4, 0), MapRangeError);

  MapOptions bad = o;
  bad.speed.low = Extrapolation::Origin;
  CHECK_THROWS_WITH(ForceMap(linear_map(), bad), Contains("low end of the depth of cut only"));
}

TEST_CASE("force map data validation", "[coupling][interp]") {
  ForceMapData m = linear_map();
  m.doc_m = {1e-3, 0.5e-3, 2e-3};
  CHECK_THROWS_WITH(validate(m), Contains("'doc_m' is not strictly increasing at node 1"));
  m = linear_map();
  m.fn_N_m.pop_back();
  CHECK_THROWS_WITH(validate(m), Contains("'fn_N_m' has 11 values; the axes need 12"));
  m = linear_map();
  m.ft_se_N_m[3] = -1;
  CHECK_THROWS_WITH(validate(m), Contains("finite standard error"));
  m = linear_map();
  m.speed_m_s = {1.0};
  m.ft_N_m.resize(3);
  CHECK_THROWS_WITH(validate(m), Contains("'speed_m_s' has 1 node(s)"));
}
