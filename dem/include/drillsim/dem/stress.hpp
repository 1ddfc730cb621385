#pragma once
// Love–Weber stress: σᵢⱼ = (1/V) Σ_c fᵢᶜ lⱼᶜ over the contacts c of a particle (or region), with
// fᶜ the force on the particle at contact c and lᶜ the vector from its centre to the contact
// point. Compression negative (a pressurised specimen has σ ≈ −pI).
namespace drillsim::dem {

struct Stress2 {
  double xx = 0.0, xy = 0.0, yx = 0.0, yy = 0.0;  ///< [Pa]
  double mean() const { return 0.5 * (xx + yy); }  ///< 2D mean stress (σxx + σyy)/2
};

}  // namespace drillsim::dem
