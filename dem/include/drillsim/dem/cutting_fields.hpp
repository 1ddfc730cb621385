#pragma once
// Time-averaged fields in the cutter frame on a regular grid, for the heat maps of the seed's
// Fig. 8 (normal contact force, relative velocity) and Fig. 13 (volumetric stress), averaged
// over the cutting distance (seed §3.3, §4.1, after [21]).
//
// Cutter frame: x forward (cutting direction), y up, origin at the cutter's tip reference
// (cutting_cutter.hpp). Cell (ix, iy) covers [x_min + ix·dx, x_min + (ix+1)·dx) ×
// [y_min + iy·dy, ...); arrays are row-major, index iy·nx + ix.
//  - normal force: per interacting pair (touching or bonded) at its contact point, the normal
//    force of the particle portion incl. dashpot plus the bond's normal force (seed Eq. 2,
//    compression positive) [N per metre of depth]; mean over all pair-samples in the cell;
//  - relative velocity: |v_B + ω_B × r_B − v_A − ω_A × r_A| at the contact point [m/s]; mean
//    over the same pair-samples;
//  - stress: Love–Weber σᵢⱼ = (1/V) Σ fᵢ lⱼ over the particles whose centre is in the cell,
//    V = cell area × t, averaged over the samples (empty space contributes zero, as in a region
//    average); volumetric stress = (σxx + σyy)/2, compression negative.
#include "drillsim/dem/simulation.hpp"

#include <cstddef>
#include <string>
#include <vector>

namespace drillsim::dem {

struct FieldGridParams {
  bool enabled = true;
  double x_min_m = -3e-3, x_max_m = 5e-3;  ///< cutter frame [m]; x_max > x_min
  double y_min_m = -3e-3, y_max_m = 3e-3;  ///< y_max > y_min
  std::size_t nx = 40, ny = 30;            ///< cells; [1, 2000]
  std::size_t sample_every = 500;          ///< DEM steps between samples; ≥ 1
  void validate(const std::string& prefix = "fields.") const;
  /// The case-facing table (docs/DESIGN.md §7; defaults: the member initializers).
  static const params::Descriptor<FieldGridParams>& descriptor();
  double dx() const { return (x_max_m - x_min_m) / static_cast<double>(nx); }
  double dy() const { return (y_max_m - y_min_m) / static_cast<double>(ny); }
};

struct StateAccess;  // checkpoints (state_io.hpp, src/state.cpp)

class CutterFrameFields {
 public:
  explicit CutterFrameFields(const FieldGridParams& p = {});
  /// Add one sample of the current state with the cutter's tip at (tip_x, tip_y).
  void accumulate(const Simulation& sim, double tip_x_m, double tip_y_m);
  void clear();
  const FieldGridParams& grid() const { return g_; }
  std::size_t samples() const { return samples_; }
  std::size_t cells() const { return g_.nx * g_.ny; }
  /// Cell index of a cutter-frame point, or cells() when outside the grid.
  std::size_t cell_of(double x_m, double y_m) const;

  std::vector<double> normal_force_N() const;         ///< NaN where no pair was seen
  std::vector<double> relative_velocity_m_s() const;  ///< NaN where no pair was seen
  std::vector<double> stress_xx_Pa() const;
  std::vector<double> stress_yy_Pa() const;
  std::vector<double> stress_xy_Pa() const;           ///< symmetric part ½(σxy + σyx)
  std::vector<double> volumetric_stress_Pa() const;   ///< (σxx + σyy)/2
  std::vector<double> pairs_per_sample() const;       ///< mean number of pairs in the cell
  std::vector<double> particles_per_sample() const;   ///< mean particle centres in the cell

 private:
  friend struct StateAccess;
  FieldGridParams g_;
  std::size_t samples_ = 0;
  std::vector<double> fn_, vr_, npair_, sxx_, syy_, sxy_, npart_;
};

}  // namespace drillsim::dem
