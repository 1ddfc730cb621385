// Regenerative depth of cut (state-dependent delay, method of lines): the default solver
// settings against a tight reference, the steady state of the smoothed model, the cell-count
// rule at low RPM, and lift-off with surface memory.
#include "drillsim/drillstring/stability.hpp"
#include "drillsim/drillstring/time_domain.hpp"
#include "test_doubles.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

using namespace drillsim;

namespace {
// 1.1 km of 5-in drill pipe on 100 m of 6¾-in collars, prescribed top speed and block velocity
// (3 mm/s: 1.5 mm per revolution at 120 rpm), gravity on: the static stretch (~0.5 m) dwarfs
// the per-blade depth (75-300 µm). A soft rock (ε = 30 MPa) and 10 % axial damping keep
// steady drilling stable for 5 and 20 blades at 120 rpm, so the reference is a smooth transient.
ds::StringParams regen_string(int blades, double rpm) {
  ds::StringParams p = test::short_string();
  p.sections[0].length_m = 1100.0;
  p.sections[0].max_element_m = 100.0;
  p.sections[1].max_element_m = 10.0;
  p.top.mode = ds::TopMode::Prescribed;
  p.top.rpm = rpm;
  p.axial.mode = ds::AxialMode::TopVelocity;
  p.axial.top_velocity_m_s = 3e-3 * rpm / 120.0;  // 1.5 mm per revolution at any speed
  p.damping.axial_ratios = {0.1};
  p.bit.blades = blades;
  return p;
}

std::shared_ptr<ds::CuttingFrictionLaw> soft_rock(double eps_Pa = 30e6) {
  ds::CuttingFrictionParams b = test::rate_law(0.0);
  b.specific_energy_Pa = eps_Pa;
  return std::make_shared<ds::CuttingFrictionLaw>(b);
}

ds::ModelOptions regen(int cells) {
  ds::ModelOptions o;
  o.doc = ds::DocModel::Regenerative;
  o.delay_cells = cells;
  return o;
}

struct Series {
  std::vector<double> doc, doc_signed, wob;
};

// Depth of cut (clipped and signed) and WOB sampled at 2 kHz over T from the start y0.
Series sampled(const ds::DrillStringSystem& sys, const ds::IntegratorOptions& io, double T, const Eigen::VectorXd& y0) {
  ds::TimeRunOptions o;
  o.duration_s = T;
  o.sample_rate_Hz = 2000.0;
  o.integrator = io;
  Series s;
  ds::run_time(sys, y0, o, [&](double, const Eigen::VectorXd& y) {
    s.doc.push_back(sys.doc(y.data()));
    s.doc_signed.push_back(sys.doc_signed(y.data()));
    s.wob.push_back(sys.bit_load(y.data()).wob_N);
    return true;
  });
  return s;
}

Series run(const ds::DrillStringSystem& sys, const ds::IntegratorOptions& io, double T,
           double kick_rad_s, double axial_kick_m_s = 0.0) {
  Eigen::VectorXd y0 = sys.steady_state();
  const int b = sys.nodes() - 1;
  y0[sys.theta_index(b) + 1] += kick_rad_s;
  y0[sys.axial_index(b) + 1] += axial_kick_m_s;
  return sampled(sys, io, T, y0);
}

// Dormand–Prince 5(4) at rtol 1e-10: agrees with itself at 1e-12 to 3e-8 % of the depth and
// with CVODE BDF at 1e-10 to 2e-6 % on these runs.
ds::IntegratorOptions tight(const ds::DrillStringSystem& sys) {
  ds::IntegratorOptions o;
  o.method = ds::Method::DoPri5;
  o.rtol = 1e-10;
  o.atol = ds::state_tolerances(sys, 1e-13, 1e-11, 1e-14, 1e-12);
  return o;
}

struct Errors { double doc_rel, wob_N, wob_ptp_N; };
Errors compare(const Series& a, const Series& ref, double d0) {
  REQUIRE(a.doc.size() == ref.doc.size());
  Errors e{0, 0, 0};
  const auto [lo, hi] = std::minmax_element(ref.wob.begin(), ref.wob.end());
  e.wob_ptp_N = *hi - *lo;
  for (std::size_t i = 0; i < a.doc.size(); ++i) {
    e.doc_rel = std::max(e.doc_rel, std::abs(a.doc[i] - ref.doc[i]) / d0);
    e.wob_N = std::max(e.wob_N, std::abs(a.wob[i] - ref.wob[i]));
  }
  return e;
}
}  // namespace

TEST_CASE("regenerative: default solver settings match a tight reference", "[time][regenerative]") {
  // A 0.05 rad/s bit-speed kick on steady drilling at 120 rpm, 5 s. Targets: depth of cut within
  // 0.1 % of its steady value and WOB within 10 % of its (small: 1-5 N) peak-to-peak. Before,
  // the defaults (absolute states, BDF up to order 5) were off by 1.6-77 % in depth.
  struct Variant { int blades, cells; ds::TopMode top; ds::AxialMode axial; };
  const Variant variants[] = {
      {5, 100, ds::TopMode::Prescribed, ds::AxialMode::TopVelocity},
      {5, 400, ds::TopMode::Prescribed, ds::AxialMode::TopVelocity},
      {20, 100, ds::TopMode::Prescribed, ds::AxialMode::TopVelocity},
      {20, 400, ds::TopMode::Prescribed, ds::AxialMode::TopVelocity},
      {20, 100, ds::TopMode::PI, ds::AxialMode::TopVelocity},
      {20, 100, ds::TopMode::Prescribed, ds::AxialMode::HookLoad},
  };
  for (const Variant& v : variants) {
    ds::StringParams p = regen_string(v.blades, 120.0);
    p.top.mode = v.top;
    p.axial.mode = v.axial;
    p.axial.wob_N = 3.9e3;  // hook_load: about the top-velocity case's WOB
    const ds::DrillStringSystem sys(p, soft_rock(), regen(v.cells));
    const double d0 = sys.operating_point().doc_m;
    const Series ref = run(sys, tight(sys), 5.0, 0.05);
    const Series def = run(sys, ds::default_integrator_options(sys), 5.0, 0.05);
    const Errors e = compare(def, ref, d0);
    INFO(v.blades << " blades, " << v.cells << " cells, top " << (v.top == ds::TopMode::PI ? "PI" : "prescribed")
         << ", axial " << (v.axial == ds::AxialMode::HookLoad ? "hook load" : "top velocity")
         << ": depth error " << 100 * e.doc_rel << " %, WOB error " << e.wob_N << " N of peak-to-peak "
         << e.wob_ptp_N << " N");
    REQUIRE(e.wob_ptp_N > 0.5);  // the kick does move the bit axially
    CHECK(e.doc_rel <= 1e-3);
    CHECK(e.wob_N <= 0.1 * e.wob_ptp_N);
  }
}

TEST_CASE("regenerative: steady state of the smoothed model is an equilibrium", "[regenerative]") {
  // A smoothing width comparable to the per-blade depth h = 75 µm makes the bias of the smooth
  // max visible: each blade removes r(U − s_M) = h, so d = N r⁻¹(h) = 2πV/Ω − N w²/(4h).
  for (ds::AxialMode axial : {ds::AxialMode::TopVelocity, ds::AxialMode::HookLoad}) {
    ds::StringParams p = regen_string(20, 120.0);
    p.axial.mode = axial;
    p.axial.wob_N = 3.9e3;
    ds::ModelOptions o = regen(100);
    o.doc_smoothing_m = 3e-5;
    const ds::DrillStringSystem sys(p, soft_rock(), o);
    const ds::OperatingPoint& op = sys.operating_point();
    const double w = o.doc_smoothing_m, N = p.bit.blades;
    const double h = 2 * M_PI * op.rop_m_s / (N * op.omega_rad_s);
    INFO((axial == ds::AxialMode::HookLoad ? "hook load" : "top velocity"));
    CHECK(op.doc_m == Approx(N * (h - w * w / (4 * h))).epsilon(1e-12));
    if (axial == ds::AxialMode::TopVelocity) CHECK(h == Approx(2 * M_PI * 3e-3 / (N * 4 * M_PI)).epsilon(1e-12));
    const Eigen::VectorXd ys = sys.steady_state();
    CHECK(sys.doc(ys.data()) == Approx(op.doc_m).epsilon(1e-12));
    CHECK(sys.bit_load(ys.data()).wob_N == Approx(op.wob_N).epsilon(1e-12));
    // f(y_s) = 0: the surface rows to rounding of V = 3 mm/s, the others to rounding of the
    // forces (accelerations ≤ 1e-9 m/s²).
    Eigen::VectorXd f(sys.size());
    sys.rhs(0.0, ys.data(), f.data());
    CHECK(f.cwiseAbs().maxCoeff() < 1e-9);
    // And it stays there: 2 s without a kick drift by less than 1e-9 of the depth.
    const Series s = run(sys, ds::default_integrator_options(sys), 2.0, 0.0);
    double drift = 0;
    for (double d : s.doc) drift = std::max(drift, std::abs(d - op.doc_m));
    CHECK(drift < 1e-9 * op.doc_m);
  }
}

TEST_CASE("regenerative: the cell rule resolves the delay at low RPM", "[stability][regenerative]") {
  // At 5 and 10 rpm the delay between blades is 2.4 s and 1.2 s, and a 4 Hz mode grows; the
  // fastest reported mode (5th torsional, 5.5 Hz) with 40 cells per wavelength gives the cell
  // count. Converged: Richardson extrapolation of 400 and 800 cells (the scheme is second
  // order). A fixed 100 cells (the old default) gives a quarter of the growth at 5 rpm.
  const int blades = 5, report = 5;
  for (double rpm : {5.0, 10.0}) {
    const ds::StringParams p = regen_string(blades, rpm);
    auto growth = [&](int cells) {
      const ds::DrillStringSystem sys(p, soft_rock(), regen(cells));
      ds::StabilityAnalyzer an(sys, {}, report);
      return an.at(rpm, 0.0).max_growth_rate;
    };
    const ds::DrillStringSystem probe(p, soft_rock(), regen(4));
    const double f = ds::torsional_mode_frequency_Hz(probe, report);
    const ds::DelayResolution r = ds::delay_resolution(blades, rpm, f, 100, 40.0);
    CHECK(r.delay_s == Approx(60.0 / (blades * rpm)).epsilon(1e-14));
    CHECK(r.cells_needed == static_cast<int>(std::ceil(40.0 * f * r.delay_s)));
    CHECK_FALSE(r.resolved);  // 100 cells: fewer than 40 per wavelength
    const double g400 = growth(400), g800 = growth(800);
    const double converged = g800 + (g800 - g400) / 3.0;
    const double g_rule = growth(r.cells_needed), g_old = growth(100);
    INFO(rpm << " rpm: " << r.cells_needed << " cells by the rule: growth " << g_rule << " 1/s; 100 cells: "
         << g_old << "; converged " << converged << " (400: " << g400 << ", 800: " << g800 << ")");
    REQUIRE(converged > 0.1);
    CHECK(g_rule == Approx(converged).epsilon(0.05));
    CHECK(std::abs(g_old - converged) > 0.1 * converged);  // what the rule fixes
  }
}

TEST_CASE("regenerative: delay resolution arithmetic", "[regenerative]") {
  CHECK(ds::blade_delay_s(5, 4 * M_PI) == Approx(0.1).epsilon(1e-15));
  CHECK(std::isinf(ds::blade_delay_s(5, 0.0)));
  CHECK(ds::delay_cells_needed(0.1, 30.0, 40.0) == 120);
  CHECK(ds::delay_cells_needed(0.001, 1.0, 40.0) == 4);  // never below the model's minimum
  const ds::DelayResolution r = ds::delay_resolution(5, 120.0, 30.0, 100, 40.0);
  CHECK(r.cells_needed == 120);
  CHECK(r.cells_per_wavelength == Approx(100.0 / 3.0).epsilon(1e-12));
  CHECK_FALSE(r.resolved);
  CHECK(ds::delay_resolution(5, 120.0, 30.0, 120, 40.0).resolved);
}

TEST_CASE("regenerative: lift-off keeps the surface memory, doc_m is the clipped depth", "[time][regenerative]") {
  // The whole string is kicked upward at 0.02 m/s: the bit leaves the rock for a while (the
  // signed depth N(U − s_M) < 0), the surface behind the blades is carried unchanged, and on
  // landing the bit meets the rock it left: the WOB overshoots its steady value. The default
  // settings follow the tight reference through lift-off and landing.
  // (Measured: 0.16 s off bottom, WOB <= 4 N there, landing peak 2.9× the steady 3.9 kN.)
  const ds::StringParams p = regen_string(5, 120.0);
  const ds::DrillStringSystem sys(p, soft_rock(), regen(100));
  const double d0 = sys.operating_point().doc_m, W0 = sys.operating_point().wob_N;
  auto kicked = [&](const ds::IntegratorOptions& io) {
    Eigen::VectorXd y0 = sys.steady_state();
    for (int i = 1; i < sys.nodes(); ++i) y0[sys.axial_index(i) + 1] -= 0.02;
    return sampled(sys, io, 2.0, y0);
  };
  const Series ref = kicked(tight(sys));
  const Series def = kicked(ds::default_integrator_options(sys));
  long off = 0;
  double wob_off = 0, wob_max = 0, dmin = 0;
  for (std::size_t i = 0; i < ref.doc.size(); ++i) {
    CHECK(ref.doc[i] == std::max(0.0, ref.doc_signed[i]));
    dmin = std::min(dmin, ref.doc_signed[i]);
    if (ref.doc_signed[i] < -d0) { ++off; wob_off = std::max(wob_off, ref.wob[i]); }
    wob_max = std::max(wob_max, ref.wob[i]);
  }
  const Errors e = compare(def, ref, d0);
  INFO("off bottom " << static_cast<double>(off) / 2000.0 << " s, deepest gap " << dmin << " m (d0 " << d0 << "), WOB off bottom <= "
       << wob_off << " N, peak " << wob_max << " N (steady " << W0 << "); default vs reference: depth "
       << 100 * e.doc_rel << " %, WOB " << e.wob_N << " N");
  REQUIRE(off > 100);                // off bottom for more than 50 ms, by more than d0
  CHECK(wob_off < 0.02 * W0);        // no load while the bit is off the rock
  CHECK(wob_max > 1.5 * W0);         // landing on the remembered surface
  // Lift-off and landing are sharp (smooth max of width 1 µm): measured 0.9 % of d0 in depth
  // and 0.3 % of the peak in WOB at the default settings.
  CHECK(e.doc_rel <= 0.02);
  CHECK(e.wob_N <= 0.01 * wob_max);
}
