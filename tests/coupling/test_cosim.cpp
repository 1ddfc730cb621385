// Inline co-simulation (coupling/cosim.hpp, docs/COUPLING.md §10): the analytic stand-in cutter
// behind the coupling interface converges to the map-based string run as the coupling interval
// h → 0 at the order of the scheme; the cutters' work equals the string's bit work; the result
// does not depend on the thread count.
#include "../drillstring/test_doubles.hpp"
#include "coupling_fixtures.hpp"
#include "drillsim/coupling/cosim.hpp"
#include "drillsim/drillstring/time_domain.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <sstream>

using namespace drillsim;

namespace {

// A short string drilling at a prescribed block velocity: the depth of cut per revolution
// comes from the string's axial state (quasi-static d = 2πV/Ω), so the cutters are driven in
// depth. Coarse elements keep the test fast; the BHA's modes lie at 2–40 Hz.
ds::StringParams cosim_string() {
  ds::StringParams p = test::short_string();  // the unit-test string of the drill-string tests
  p.sections[0].max_element_m = 60.0;
  p.sections[1].max_element_m = 10.0;
  p.axial.mode = ds::AxialMode::TopVelocity;
  p.axial.top_velocity_m_s = 0.004;
  return p;
}

struct Fixture {
  std::shared_ptr<coupling::SyntheticRateLaw> model = std::make_shared<coupling::SyntheticRateLaw>(coupling::SyntheticRateParams{});
  std::shared_ptr<coupling::MapBitLaw> law = std::make_shared<coupling::MapBitLaw>(model, test::tiled_bit(5, 7));
  ds::DrillStringSystem sys{cosim_string(), law, ds::ModelOptions{}};
  double kick = 2.0;  // rad/s on the bit

  Eigen::VectorXd y0() const {
    Eigen::VectorXd y = sys.steady_state();
    y[sys.theta_index(sys.nodes() - 1) + 1] += kick;
    return y;
  }
  ds::IntegratorOptions tight() const {
    ds::IntegratorOptions o = ds::default_integrator_options(sys);
    // Every interval restarts the integrator, so its error adds up over the intervals: tight
    // enough that 8000 restarts stay below the coupling error of the finest interval.
    o.rtol = 1e-12;
    for (double& a : o.atol) a *= 1e-7;
    return o;
  }
  std::unique_ptr<coupling::CoSimulation> cosim(double h, double T, coupling::CouplingScheme s, int K = 7,
                                                int threads = 1) const {
    auto g = coupling::live_groups(*law, K);
    std::vector<std::unique_ptr<coupling::LiveCutter>> cut;
    for (const auto& x : g) cut.push_back(std::make_unique<coupling::AnalyticCutter>(model, x.wear_m, 0.0));
    coupling::CosimOptions o;
    o.interval_s = h;
    o.duration_s = T;
    o.scheme = s;
    o.threads = threads;
    o.integrator = tight();
    auto c = std::make_unique<coupling::CoSimulation>(sys, g, std::move(cut), o, y0());
    c->start(0.0);
    while (!c->done()) c->step();
    return c;
  }
  /// Bit speed of the map-based run at t = 0, dt, 2 dt, ... up to T.
  std::vector<double> reference(double dt, double T) const {
    ds::TimeRunOptions o;
    o.duration_s = T;
    o.sample_rate_Hz = 1.0 / dt;
    o.integrator = tight();
    std::vector<double> w;
    ds::run_time(sys, y0(), o, [&](double, const Eigen::VectorXd& y) {
      w.push_back(sys.node_omega(y.data(), sys.nodes() - 1));
      return true;
    });
    return w;
  }
};

// RMS bit-speed difference at the coarse interval's boundaries.
double rms_error(const coupling::CoSimulation& c, const std::vector<double>& ref, double h0) {
  const auto& R = c.records();
  double e = 0;
  long n = 0;
  for (const auto& r : R) {
    const double k = r.t_end_s / h0;
    if (std::abs(k - std::round(k)) > 1e-6) continue;
    const auto i = static_cast<std::size_t>(std::llround(k));
    if (i < ref.size()) {
      e += std::pow(r.omega_bit_rad_s - ref[i], 2);
      ++n;
    }
  }
  return std::sqrt(e / static_cast<double>(n));
}

}  // namespace

TEST_CASE("live groups: all groups reproduce the bit law's sum, fewer keep its weights", "[cosim]") {
  Fixture f;
  const auto all = coupling::live_groups(*f.law, 7);
  REQUIRE(all.size() == 7u);
  const double w0 = 2 * M_PI * 100 / 60, d = 2e-3;
  const ds::BitLoad L = f.law->evaluate(w0, d);
  double T = 0, W = 0;
  for (const auto& g : all) {
    const auto F = f.model->at(g.radius_m * std::sqrt(w0 * w0 + 1e-4), g.share * d, g.wear_m, false);
    T += g.torque_weight_m2 * F.ft_N_m;
    W += g.wob_weight_m * F.fn_N_m;
  }
  CHECK(T * std::tanh(w0 / 0.01) == Approx(L.tob_N_m).epsilon(1e-12));
  CHECK(W == Approx(L.wob_N).epsilon(1e-12));
  for (int K : {1, 3}) {
    const auto g = coupling::live_groups(*f.law, K);
    REQUIRE(g.size() == static_cast<std::size_t>(K));
    double rw = 0, w = 0;
    std::size_t n = 0;
    for (const auto& x : g) {
      rw += x.torque_weight_m2;
      w += x.wob_weight_m;
      n += x.cutters.size();
    }
    CHECK(n == 35u);
    CHECK(rw == Approx(0.108 * 0.108 / 2 * 5).epsilon(1e-12));  // Σ r w over 5 tiled blades
    CHECK(w == Approx(0.108 * 5).epsilon(1e-12));
  }
  CHECK_THROWS_AS(coupling::live_groups(*f.law, 8), std::invalid_argument);
  CHECK_THROWS_AS(coupling::live_groups(*f.law, 0), std::invalid_argument);
}

TEST_CASE("cosim with the analytic stand-in converges to the map-based run: hold O(h), extrapolation O(h^2)",
          "[cosim][convergence]") {
  Fixture f;
  const double T = 0.1, h0 = 2e-4;
  const std::vector<double> ref = f.reference(h0, T);
  for (auto scheme : {coupling::CouplingScheme::Hold, coupling::CouplingScheme::Extrapolate}) {
    std::vector<double> e;
    for (double h : {h0, h0 / 2, h0 / 4, h0 / 8, h0 / 16}) e.push_back(rms_error(*f.cosim(h, T, scheme), ref, h0));
    // Orders over the halvings below h0 (at h0 = 2e-4 s the extrapolating scheme is past its
    // stability limit on this string: docs/COUPLING.md §10).
    const double p1 = std::log2(e[1] / e[2]), p2 = std::log2(e[2] / e[3]), p3 = std::log2(e[3] / e[4]);
    INFO(coupling::to_string(scheme) << ": RMS errors " << e[0] << " " << e[1] << " " << e[2] << " " << e[3] << " " << e[4]
                                      << " rad/s, orders " << p1 << " " << p2 << " " << p3);
    const double order = scheme == coupling::CouplingScheme::Hold ? 1.0 : 2.0;
    CHECK(std::abs(p1 - order) < 0.1);
    CHECK(std::abs(p2 - order) < 0.1);
    CHECK(std::abs(p3 - order) < 0.1);
    CHECK(e[4] < 1e-4 * f.kick);
  }
}

TEST_CASE("cosim energy: the cutters' work equals the string's bit work", "[cosim][energy]") {
  Fixture f;
  for (auto scheme : {coupling::CouplingScheme::Hold, coupling::CouplingScheme::Extrapolate}) {
    std::vector<double> e;
    for (double h : {1e-4, 5e-5}) {
      auto c = f.cosim(h, 0.1, scheme);
      e.push_back(c->energy_balance_rel_error());
      CHECK(c->work_string_J() > 0);
    }
    INFO(coupling::to_string(scheme) << ": energy balance " << e[0] << " at h = 1e-4 s, " << e[1] << " at 5e-5 s");
    CHECK(e[1] < 1e-3);
    CHECK(e[1] < e[0]);
  }
}

TEST_CASE("cosim: cutters on threads give the same result as one thread", "[cosim][threads]") {
  Fixture f;
  auto a = f.cosim(2e-4, 0.02, coupling::CouplingScheme::Extrapolate, 7, 1);
  auto b = f.cosim(2e-4, 0.02, coupling::CouplingScheme::Extrapolate, 7, 3);
  REQUIRE(a->records().size() == b->records().size());
  for (std::size_t i = 0; i < a->records().size(); ++i) {
    CHECK(a->records()[i].omega_bit_rad_s == b->records()[i].omega_bit_rad_s);
    CHECK(a->records()[i].tob_cutters_N_m == b->records()[i].tob_cutters_N_m);
  }
}

TEST_CASE("cosim refuses what it cannot do", "[cosim][errors]") {
  Fixture f;
  auto g = coupling::live_groups(*f.law, 1);
  coupling::CosimOptions o;
  auto make = [&](double h) {
    std::vector<std::unique_ptr<coupling::LiveCutter>> cut;
    cut.push_back(std::make_unique<coupling::AnalyticCutter>(f.model, 0.0, 0.0));
    o.interval_s = h;
    coupling::CoSimulation c(f.sys, g, std::move(cut), o, f.y0());
  };
  CHECK_THROWS_AS(make(0.0), std::invalid_argument);
  CHECK_NOTHROW(make(1e-4));
  CHECK(coupling::whole_steps(1.04e-4, 1e-5) == Approx(1e-4).epsilon(1e-12));
  CHECK(coupling::whole_steps(1e-7, 1e-5) == Approx(1e-5).epsilon(1e-12));
}

TEST_CASE("cosim: a failing live cutter stops the run with the string history kept", "[cosim][errors]") {
  // The stand-in, failing at its fifth coupled interval as a DEM domain whose grains run away.
  struct Failing : coupling::AnalyticCutter {
    using AnalyticCutter::AnalyticCutter;
    int n = 0;
    coupling::CutterResponse advance(const coupling::CutterCommand& c) override {
      if (++n == 6) throw dem::DomainError("grain count beyond the limit");
      return AnalyticCutter::advance(c);
    }
  };
  Fixture f;
  auto g = coupling::live_groups(*f.law, 1);
  std::vector<std::unique_ptr<coupling::LiveCutter>> cut;
  cut.push_back(std::make_unique<Failing>(f.model, 0.0, 0.0));
  coupling::CosimOptions o;
  o.interval_s = 1e-4;
  o.duration_s = 1e-2;
  o.integrator = f.tight();
  coupling::CoSimulation c(f.sys, g, std::move(cut), o, f.y0());
  c.start(0.0);  // the start interval is the first advance
  std::string what;
  try {
    while (!c.done()) c.step();
  } catch (const coupling::CutterFailure& e) {
    what = e.what();
    CHECK(e.cutter() == 0);
  }
  CHECK(what.find("grain count beyond the limit") != std::string::npos);
  CHECK(what.find("live cutter 1") != std::string::npos);
  REQUIRE(c.records().size() == 5u);  // four complete intervals and the failed one's string part
  CHECK(std::isfinite(c.records()[3].tob_cutters_N_m));
  CHECK(std::isnan(c.records()[4].tob_cutters_N_m));
  CHECK(c.records()[4].t_end_s == Approx(5e-4).epsilon(1e-12));
  double ws = 0;  // the energy account covers the completed intervals only
  for (int k = 0; k < 4; ++k) ws += c.records()[k].work_string_torque_J + c.records()[k].work_string_axial_J;
  CHECK(c.work_string_J() == Approx(ws).epsilon(1e-14));
}

TEST_CASE("cosim checkpoint: a resumed run equals the uninterrupted one bitwise", "[cosim][checkpoint]") {
  Fixture f;
  for (const auto scheme : {coupling::CouplingScheme::Hold, coupling::CouplingScheme::Extrapolate}) {
    INFO(coupling::to_string(scheme));
    const double h = 2e-4, T = 0.01;  // 50 intervals, a checkpoint after 23
    auto straight = f.cosim(h, T, scheme, 3);
    auto g = coupling::live_groups(*f.law, 3);
    coupling::CosimOptions o;
    o.interval_s = h;
    o.duration_s = T;
    o.scheme = scheme;
    o.integrator = f.tight();
    auto cutters = [&] {
      std::vector<std::unique_ptr<coupling::LiveCutter>> cut;
      for (const auto& x : g) cut.push_back(std::make_unique<coupling::AnalyticCutter>(f.model, x.wear_m, 0.0));
      return cut;
    };
    coupling::CoSimulation::Checkpoint ck;
    {
      coupling::CoSimulation a(f.sys, g, cutters(), o, f.y0());
      a.start(0.0);
      for (int k = 0; k < 23; ++k) a.step();
      ck = a.checkpoint();
    }
    REQUIRE(ck.cutters.size() == 3u);
    auto cut = cutters();
    for (std::size_t k = 0; k < cut.size(); ++k) {
      std::istringstream is(ck.cutters[k]);
      cut[k]->load_state(is);
    }
    coupling::CoSimulation b(f.sys, g, std::move(cut), o, f.sys.steady_state());  // y0 is replaced by the checkpoint's
    b.resume(ck.master);
    CHECK(b.intervals_done() == 23);
    while (!b.done()) b.step();
    const auto& ra = straight->records();
    const auto& rb = b.records();
    REQUIRE(ra.size() == 50u);
    REQUIRE(rb.size() == ra.size());
    CHECK(std::memcmp(ra.data(), rb.data(), ra.size() * sizeof(coupling::IntervalRecord)) == 0);
    CHECK(b.state() == straight->state());
    CHECK(b.work_cutters_J() == straight->work_cutters_J());
    CHECK(b.integrator_steps() > 0);
    // A checkpoint of another set-up is refused, naming what differs.
    o.interval_s = 1e-4;
    coupling::CoSimulation c(f.sys, g, cutters(), o, f.y0());
    CHECK_THROWS_WITH(c.resume(ck.master), Catch::Matchers::Contains("coupling interval"));
    o.interval_s = h;
    o.duration_s = 0.004;  // 20 intervals: fewer than the checkpoint holds
    coupling::CoSimulation d(f.sys, g, cutters(), o, f.y0());
    CHECK_THROWS_AS(d.resume(ck.master), std::invalid_argument);
  }
}
