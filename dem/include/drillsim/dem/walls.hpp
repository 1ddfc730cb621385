#pragma once
// Rigid walls: infinite lines (one-sided half-planes) and polylines (meshes: segment and vertex
// contacts) with prescribed motion. Wall contacts use the particle laws (linear or
// elastoplastic normal, incremental tangential spring with Coulomb friction) with their own
// constants, and keep their tangential history.
#include <string>
#include <vector>

namespace drillsim::dem {

/// Contact law between a particle and a wall. kₙ = E_w·t (the linear particle formula for a
/// partner of equal radius), kₛ = kₙ/κ_w, |Fₛ| ≤ μ_w Fₙ.
struct WallLaw {
  double modulus_Pa = 62e9;     ///< E_w; > 0
  double stiffness_ratio = 2.5; ///< κ_w; > 0
  double friction = 0.5;        ///< μ_w; ≥ 0
  double damping_normal_ratio = 0.0;  ///< ζₙ (m_eff = particle mass); 0 ≤ ζ < 1
  double damping_shear_ratio = 0.0;   ///< ζₛ; 0 ≤ ζ < 1
  bool elastoplastic = false;         ///< seed Eq. 3–4 in the normal direction
  double yield_overlap_m = 2e-6;      ///< δ_p; > 0
  double hardening_ratio = 0.5;       ///< k_h/k_e in [0, 1]
  void validate(const std::string& prefix = "wall.") const;
};

/// Infinite line through (px, py) with unit normal (nx, ny) pointing into the particle side.
/// One-sided: a particle is pushed back even when its centre has crossed the line.
/// Moves with velocity (vx, vy); the moment is reported about (px, py).
struct LineWall {
  double px_m = 0.0, py_m = 0.0;
  double nx = 0.0, ny = 1.0;  ///< normalised on add
  double vx_m_s = 0.0, vy_m_s = 0.0;
  WallLaw law;
};

/// Polyline mesh (e.g. the cutter profile). Vertices in world coordinates at the time it is
/// added; it then translates with (vx, vy) and rotates with ω about the pivot, which moves with
/// the translation. Contacts are two-sided: a disk touches a segment interior (normal ⟂ segment)
/// or a vertex (normal from the vertex to the centre, e.g. at a convex corner).
struct MeshWall {
  std::vector<double> x_m, y_m;  ///< ≥ 2 vertices
  bool closed = false;           ///< segment from the last vertex back to the first
  double pivot_x_m = 0.0, pivot_y_m = 0.0;  ///< rotation centre and moment reference
  double vx_m_s = 0.0, vy_m_s = 0.0;
  double omega_rad_s = 0.0;
  WallLaw law;
};

/// Load on a wall from the particles, from the last force evaluation.
struct WallLoad {
  double fx_N = 0.0, fy_N = 0.0;  ///< total force on the wall
  double moment_N_m = 0.0;        ///< about the wall's reference point (line point / pivot)
  double work_J = 0.0;            ///< cumulative work done by the wall on the particles
  std::size_t contacts = 0;       ///< active contacts
};

}  // namespace drillsim::dem
