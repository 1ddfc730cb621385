#include "drillsim/dem/laws.hpp"

#include "drillsim/dem/pressure.hpp"
#include "drillsim/dem/walls.hpp"

namespace drillsim::dem {

void LinearContactParams::validate(const std::string& pre) const {
  require_positive(pre + "modulus_Pa", modulus_Pa);
  require_positive(pre + "stiffness_ratio", stiffness_ratio);
  require_non_negative(pre + "friction", friction);
}

void ElastoplasticParams::validate(const std::string& pre) const {
  if (!enabled) return;
  require_positive(pre + "yield_overlap_m", yield_overlap_m);
  require_range(pre + "hardening_ratio", hardening_ratio, 0.0, 1.0);
}

void RollingParams::validate(const std::string& pre) const {
  switch (model) {
    case Model::None: return;
    case Model::Tergeist:
      require_positive(pre + "plastic_moment_N_m", plastic_moment_N_m);
      free_rolling_angle_rad.validate_positive(pre + "free_rolling_angle_rad");
      return;
    case Model::Linear: require_non_negative(pre + "rolling_friction", rolling_friction); return;
  }
}

void DampingParams::validate(const std::string& pre) const {
  require_range(pre + "normal_ratio", normal_ratio, 0.0, 0.999);
  require_range(pre + "shear_ratio", shear_ratio, 0.0, 0.999);
  require_range(pre + "local_alpha", local_alpha, 0.0, 0.999);
}

void BondParams::validate(const std::string& pre) const {
  if (!enabled) return;
  require_positive(pre + "modulus_Pa", modulus_Pa);
  require_positive(pre + "stiffness_ratio", stiffness_ratio);
  require_range(pre + "radius_multiplier", radius_multiplier, 1e-3, 1.0);
  tensile_strength_Pa.validate_positive(pre + "tensile_strength_Pa");
  shear_strength_Pa.validate_positive(pre + "shear_strength_Pa");
  require_range(pre + "install_gap_ratio", install_gap_ratio, 0.0, 1.0);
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
