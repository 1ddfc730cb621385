#include "drillsim/dem/laws.hpp"

#include "drillsim/dem/pressure.hpp"
#include "drillsim/dem/walls.hpp"

#include <numbers>
#include <utility>
#include <vector>

namespace drillsim::dem {

// The descriptor tables: case keys, units, case defaults (seed Table 1, Danby marble, where
// it gives them; bond stiffness, bond radius and damping are engine defaults), the allowed
// ranges validate() checks, and the one-line docs of docs/CASES.md.

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

/// A distribution without spread (or named constant) draws nothing: Distribution::constant.
void make_constant_if_no_spread(Distribution& d) {
  if (d.kind == Distribution::Kind::Constant || d.spread == 0.0) d = Distribution::constant(d.mean);
}
}  // namespace

const params::Descriptor<LinearContactParams>& LinearContactParams::descriptor() {
  using P = LinearContactParams;
  static const params::Descriptor<P> d{
      "contact.",
      {params::real<&P::modulus_Pa>("contact_modulus_Pa", "Pa", 62e9, 0, 1e13,
                                    "contact modulus E_c: k_n = E_c t 2 min(R_A,R_B)/(R_A+R_B) (Table 1: E = 62 GPa)", true)
           .named("modulus_Pa"),
       params::real<&P::stiffness_ratio>("contact_stiffness_ratio", "-", 2.5, 0, 100, "kappa = k_n/k_s (Table 1)", true)
           .named("stiffness_ratio"),
       params::real<&P::friction>("friction", "-", 0.7, 0, 10, "Coulomb friction between particles mu (Table 1)")}};
  return d;
}

const params::Descriptor<ElastoplasticParams>& ElastoplasticParams::descriptor() {
  using P = ElastoplasticParams;
  static const params::Descriptor<P> d{
      "elastoplastic.",
      {params::boolean<&P::enabled>("elastoplastic", false,
                                    "elastoplastic normal contact of seed Eq. 3-4 (slider + hardening spring)")
           .named("enabled"),
       params::real<&P::yield_overlap_m>("yield_overlap_m", "m", 2e-6, 0, 1e-3,
                                         "yield overlap delta_p (seed: 2e-6 m); strategy D: delta_p at the reference speed",
                                         true),
       params::real<&P::hardening_ratio>("hardening_ratio", "-", 0.5, 0, 1, "hardening stiffness k_h / k_e (elastoplastic)")}};
  return d;
}

const params::Descriptor<RollingParams>& RollingParams::descriptor() {
  using P = RollingParams;
  using M = P::Model;
  static const params::Descriptor<P> d{
      "rolling.",
      {params::enumeration<&P::model>(
           "rolling_model", "tergeist", std::vector<std::pair<std::string, M>>{{"tergeist", M::Tergeist}, {"linear", M::Linear}, {"none", M::None}},
           "rolling resistance: tergeist (elastic-perfectly-plastic, k_r = M/alpha_f, seed ref. [27]), "
           "linear (PFC rrlinear, limit mu_r F_n R), none")
           .named("model"),
       params::real<&P::plastic_moment_N_m>("rolling_plastic_moment_N_m", "N m", 33.0, 0, 1e6,
                                            "plastic rolling moment M per 1 m depth (tergeist; Table 1: 33 N m)", true)
           .named("plastic_moment_N_m"),
       params::real<&P::free_rolling_angle_rad, &Distribution::mean>(
           "free_rolling_angle_deg", "deg", 0.25, 0, 90, "mean initial free-rolling angle alpha_f (tergeist; Table 1: 0.25 deg)",
           true)
           .named("free_rolling_angle_rad.mean")
           .scaled(kDeg),
       params::real<&P::free_rolling_angle_rad, &Distribution::spread>(
           "free_rolling_angle_spread_deg", "deg", 0.05, 0, 30,
           "standard deviation of alpha_f, normal cut at +-3 sd (Table 1: 0.05 deg); must be < mean/3")
           .named("free_rolling_angle_rad.spread")
           .scaled(kDeg),
       params::real<&P::rolling_friction>("rolling_friction", "-", 0.1, 0, 10, "rolling friction mu_r (linear model)")},
      // alpha_f is normal (cut at +-3 sd), constant without spread.
      [](P& p) {
        Distribution& a = p.free_rolling_angle_rad;
        a = a.spread > 0 ? Distribution::normal(a.mean, a.spread) : Distribution::constant(a.mean);
      }};
  return d;
}

const params::Descriptor<DampingParams>& DampingParams::descriptor() {
  using P = DampingParams;
  static const params::Descriptor<P> d{
      "damping.",
      {params::real<&P::normal_ratio>("damping_ratio", "-", 0.0, 0, 0.999,
                                      "viscous contact damping ratio (normal and shear dashpots)")
           .named("normal_ratio")
           .setter([](P& p, double v) { p.normal_ratio = p.shear_ratio = v; }),
       params::real<&P::local_alpha>("local_damping", "-", 0.7, 0, 0.999,
                                     "local non-viscous damping alpha (0.7: the quasi-static value of Potyondy & Cundall 2004)")
           .named("local_alpha")}};
  return d;
}

const params::Descriptor<BondParams>& BondParams::descriptor() {
  using P = BondParams;
  using K = Distribution::Kind;
  static const params::Descriptor<P> d{
      "bond.",
      {params::boolean<&P::enabled>("bond", true, "parallel bonds (Potyondy & Cundall 2004) between touching particles")
           .named("enabled"),
       params::real<&P::modulus_Pa>("bond_modulus_Pa", "Pa", 62e9, 0, 1e13, "bond modulus E_bar: k_n_bar = E_bar/(R_A+R_B)", true)
           .named("modulus_Pa"),
       params::real<&P::stiffness_ratio>("bond_stiffness_ratio", "-", 2.5, 0, 100, "kappa_bar = k_n_bar/k_s_bar", true)
           .named("stiffness_ratio"),
       params::real<&P::radius_multiplier>("bond_radius_multiplier", "-", 1.0, 1e-3, 1.0,
                                           "lambda: bond radius = lambda min(R_A,R_B)")
           .named("radius_multiplier"),
       params::real<&P::tensile_strength_Pa, &Distribution::mean>(
           "bond_tensile_strength_Pa", "Pa", 125e6, 0, 1e12, "mean bond tensile strength sigma_c (Table 1: 125 MPa)", true)
           .named("tensile_strength_Pa.mean"),
       params::real<&P::tensile_strength_Pa, &Distribution::spread>(
           "bond_tensile_strength_spread_Pa", "Pa", 25e6, 0, 1e12,
           "spread of sigma_c (Table 1: 25 MPa; normal: sd, uniform: half-width)")
           .named("tensile_strength_Pa.spread"),
       params::real<&P::shear_strength_Pa, &Distribution::mean>(
           "bond_shear_strength_Pa", "Pa", 125e6, 0, 1e12, "mean bond shear strength tau_c (Table 1: 125 MPa)", true)
           .named("shear_strength_Pa.mean"),
       params::real<&P::shear_strength_Pa, &Distribution::spread>("bond_shear_strength_spread_Pa", "Pa", 25e6, 0, 1e12,
                                                                  "spread of tau_c (Table 1: 25 MPa)")
           .named("shear_strength_Pa.spread"),
       params::enumeration<&P::tensile_strength_Pa, &Distribution::kind>(
           "bond_strength_distribution", "normal",
           std::vector<std::pair<std::string, K>>{{"normal", K::Normal}, {"uniform", K::Uniform}, {"constant", K::Constant}},
           "distribution of sigma_c and tau_c per bond (normal: cut at +-3 sd)")
           .named("strength_distribution")
           .setter([](P& p, double v) {
             p.tensile_strength_Pa.kind = p.shear_strength_Pa.kind = static_cast<K>(static_cast<int>(v));
           }),
       params::real<&P::install_gap_ratio>("bond_install_gap_ratio", "-", 0.01, 0, 1,
                                           "bond pairs whose gap is below this x min(R_A,R_B)")
           .named("install_gap_ratio")},
      [](P& p) {
        make_constant_if_no_spread(p.tensile_strength_Pa);
        make_constant_if_no_spread(p.shear_strength_Pa);
      }};
  return d;
}

void LinearContactParams::validate(const std::string& pre) const { check_fields(*this, descriptor(), pre); }

void ElastoplasticParams::validate(const std::string& pre) const {
  if (!enabled) return;
  check_fields(*this, descriptor(), pre);
}

void RollingParams::validate(const std::string& pre) const {
  if (model == Model::None) return;
  check_fields(*this, descriptor(), pre);
  if (model == Model::Tergeist) free_rolling_angle_rad.validate_positive(pre + "free_rolling_angle_rad");
}

void DampingParams::validate(const std::string& pre) const {
  check_fields(*this, descriptor(), pre);
  require_range(pre + "shear_ratio", shear_ratio, 0.0, 0.999);
}

void BondParams::validate(const std::string& pre) const {
  if (!enabled) return;
  check_fields(*this, descriptor(), pre);
  tensile_strength_Pa.validate_positive(pre + "tensile_strength_Pa");
  shear_strength_Pa.validate_positive(pre + "shear_strength_Pa");
}

void ContactModel::validate() const {
  linear.validate();
  elastoplastic.validate();
  rolling.validate();
  damping.validate();
  bond.validate();
}

BondGeometry bond_geometry(const BondParams& p, double ra, double rb) {
  BondGeometry g{};
  g.radius_m = p.radius_multiplier * std::min(ra, rb);
  g.area_m2 = 2.0 * g.radius_m * kDepth_m;
  g.inertia_m4 = 2.0 / 3.0 * g.radius_m * g.radius_m * g.radius_m * kDepth_m;
  const double kn = p.modulus_Pa / (ra + rb);  // k̄ₙ [Pa/m]
  const double ks = kn / p.stiffness_ratio;
  g.kn_area_N_m = kn * g.area_m2;
  g.ks_area_N_m = ks * g.area_m2;
  g.kn_inertia_Nm = kn * g.inertia_m4;
  g.inv_area_m2 = 1.0 / g.area_m2;
  g.radius_over_inertia_m3 = g.radius_m / g.inertia_m4;
  return g;
}

void RateDependency::validate(const std::string& pre) const {
  require_positive(pre + "reference_speed_m_s", reference_speed_m_s);
  require_finite(pre + "tensile_strength_slope_s_m", tensile_strength_slope_s_m);
  require_positive(pre + "yield_overlap_ref_m", yield_overlap_ref_m);
  require_finite(pre + "yield_overlap_slope_s", yield_overlap_slope_s);
}

RateFactors rate_factors(const RateDependency& r, double v) {
  r.validate();
  require_finite("rate.speed_m_s", v);
  const double dv = v - r.reference_speed_m_s;
  RateFactors f{1.0 + r.tensile_strength_slope_s_m * dv, r.yield_overlap_ref_m + r.yield_overlap_slope_s * dv};
  if (!(f.tensile_strength_scale > 0.0))
    throw ParameterError("rate.speed_m_s", v, "a speed with σ_c(v) > 0",
                         "strategy C scale 1 + c_σ(v − v_ref) = " + std::to_string(f.tensile_strength_scale));
  if (!(f.yield_overlap_m > 0.0))
    throw ParameterError("rate.speed_m_s", v, "a speed with δ_p(v) > 0",
                         "strategy D δ_p = " + std::to_string(f.yield_overlap_m) + " m");
  return f;
}

void WallLaw::validate(const std::string& pre) const {
  require_positive(pre + "modulus_Pa", modulus_Pa);
  require_positive(pre + "stiffness_ratio", stiffness_ratio);
  require_non_negative(pre + "friction", friction);
  require_range(pre + "damping_normal_ratio", damping_normal_ratio, 0.0, 0.999);
  require_range(pre + "damping_shear_ratio", damping_shear_ratio, 0.0, 0.999);
  if (elastoplastic) {
    require_positive(pre + "yield_overlap_m", yield_overlap_m);
    require_range(pre + "hardening_ratio", hardening_ratio, 0.0, 1.0);
  }
}

void PressureBoundaryParams::validate(const std::string& pre) const {
  require_non_negative(pre + "pressure_Pa", pressure_Pa);
  require_non_negative(pre + "probe_radius_m", probe_radius_m);
  if (redetect_every < 1) throw ParameterError(pre + "redetect_every", 0.0, ">= 1");
  if (min_chain_particles < 1) throw ParameterError(pre + "min_chain_particles", 0.0, ">= 1");
  if (sides == 0 || sides > kAllSides)
    throw ParameterError(pre + "sides", static_cast<double>(sides), "a non-empty set of PressureSide bits (1..15)");
}

}  // namespace drillsim::dem
