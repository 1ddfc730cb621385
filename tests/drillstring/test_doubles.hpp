#pragma once
// Bit laws with exactly known behaviour for tests.
#include "drillsim/drillstring/bit_rock.hpp"
#include "drillsim/drillstring/string_model.hpp"

namespace drillsim::test {

/// TOB = T0 + s (Ω − Ω0) (constant slope s), WOB = k_w d: T(Ω) at constant WOB has slope s.
class LinearLaw : public ds::BitRockLaw {
 public:
  LinearLaw(double T0, double s, double omega0, double kw = 1e8)
      : T0_(T0), s_(s), w0_(omega0), kw_(kw) {}
  ds::BitLoad evaluate(double omega, double doc) const override {
    ds::BitLoad L;
    L.tob_N_m = T0_ + s_ * (omega - w0_);
    L.dT_domega = s_;
    L.wob_N = kw_ * doc;
    L.dW_ddoc = kw_;
    return L;
  }
  double static_torque_N_m(double) const override { return T0_; }
  std::string name() const override { return "linear (test)"; }

 private:
  double T0_, s_, w0_, kw_;
};

/// No load at all: the unforced string.
class ZeroLaw : public ds::BitRockLaw {
 public:
  ds::BitLoad evaluate(double, double doc) const override {
    ds::BitLoad L;
    L.wob_N = 0.0 * doc;
    return L;
  }
  double static_torque_N_m(double) const override { return 0.0; }
  std::string name() const override { return "zero (test)"; }
};

/// A uniform steel bar of length L as one section, fixed at the top, free at the bit.
inline ds::StringParams uniform_bar(double L, double max_elem, ds::MassModel mass) {
  ds::StringParams p;
  ds::Section s;
  s.name = "bar";
  s.length_m = L;
  s.od_m = 0.127;
  s.id_m = 0.1086;
  s.max_element_m = max_elem;
  p.sections = {s};
  p.mass = mass;
  p.top.mode = ds::TopMode::Prescribed;
  p.axial.mode = ds::AxialMode::TopVelocity;
  p.axial.top_velocity_m_s = 0.0;
  p.axial.gravity_m_s2 = 0.0;
  p.bit.inertia_kg_m2 = 0.0;
  p.bit.mass_kg = 0.0;
  p.damping.torsional_ratios = {0.0};
  p.damping.axial_ratios = {0.0};
  return p;
}

}  // namespace drillsim::test

namespace drillsim::test {
/// A short HFTO-type string: 600 m of 5-in drill pipe on 100 m of 6¾-in collars, PI top drive,
/// rate-dependent bit law at constant WOB (small enough for unit tests).
inline ds::StringParams short_string() {
  ds::StringParams p;
  ds::Section dp{"drill pipe", 600.0, 0.127, 0.1086, 210e9, 80.8e9, 7850.0, 20.0, 517e6};
  ds::Section dc{"collars", 100.0, 0.1715, 0.0714, 210e9, 80.8e9, 7850.0, 2.0, 517e6};
  p.sections = {dp, dc};
  p.top.mode = ds::TopMode::PI;
  p.top.rpm = 100.0;
  p.top.inertia_kg_m2 = 500.0;
  p.top.kp_N_m_s = 500.0;
  p.top.ki_N_m = 2000.0;
  p.axial.mode = ds::AxialMode::ConstantWob;
  p.axial.wob_N = 80e3;
  p.bit.radius_m = 0.108;
  p.bit.inertia_kg_m2 = 1.0;
  p.damping.torsional_ratios = {0.01};
  p.damping.axial_ratios = {0.02};
  return p;
}
inline ds::CuttingFrictionParams rate_law(double beta) {
  ds::CuttingFrictionParams b;
  b.radius_m = 0.108;
  b.rate_sensitivity = beta;
  b.reference_rpm = 60.0;
  return b;
}
}  // namespace drillsim::test

namespace drillsim::test {
/// One element of negligible mass, fixed top, bit inertia J: J θ̈ + c θ̇ + k θ = −s θ̇.
inline ds::StringParams one_dof(double zeta, double wob_N) {
  ds::StringParams p;
  ds::Section s{"spring", 100.0, 0.127, 0.1086, 210e9, 80.8e9, 1e-3, 200.0, 517e6};
  p.sections = {s};
  p.top.mode = ds::TopMode::Prescribed;
  p.top.rpm = 60.0;
  p.axial.mode = ds::AxialMode::ConstantWob;
  p.axial.wob_N = wob_N;
  p.bit.inertia_kg_m2 = 20.0;
  p.damping.torsional_ratios = {zeta};
  return p;
}
}  // namespace drillsim::test

namespace drillsim::test {
/// The HFTO string of cases/hfto_quick.toml and bench/drillstring_bench (1800 m DP, 100 m HWDP,
/// 100 m collars; PI top drive at 60 rpm, 100 kN constant WOB) with the given element lengths
/// (HWDP: 5 × the collars').
inline ds::StringParams hfto_string(double dp_elem_m, double bha_elem_m) {
  ds::StringParams p;
  p.sections = {{"drill pipe", 1800.0, 0.127, 0.1086, 210e9, 80.8e9, 7850.0, dp_elem_m, 517e6},
                {"HWDP", 100.0, 0.127, 0.0762, 210e9, 80.8e9, 7850.0, 5.0 * bha_elem_m, 517e6},
                {"collars", 100.0, 0.1715, 0.0714, 210e9, 80.8e9, 7850.0, bha_elem_m, 517e6}};
  p.top.rpm = 60.0;
  p.top.kp_N_m_s = 300.0;
  p.top.ki_N_m = 1400.0;
  p.axial.wob_N = 100e3;
  p.bit.inertia_kg_m2 = 2.0;
  p.damping.torsional_ratios = {0.005};
  p.damping.torsional_viscous_N_m_s = 0.4;
  return p;
}
}  // namespace drillsim::test
