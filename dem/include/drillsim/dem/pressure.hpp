#pragma once
// Hydrostatic pressure boundary (docs/DESIGN.md §2; seed §3.1 after Tergeist [20]): the outer surface
// chain of the specimen is detected, and each chain segment between consecutive chain particles
// carries the force p·ℓ·t along its inward normal, split half to each of its two particles.
// Refinement (documented deviation): ℓ and the normal are those of the outer tangent line of
// the two disks, and the exposed arc of each chain disk between its two tangents is loaded too,
// so the loaded curve is the true outer envelope (a straight side of n disks carries p over its
// full length, centre span + 2R, not the centre span alone, which would give σ = −p(n−1)/n).
// All pressure forces pass through the disk centres (no torque) and cancel over a closed chain.
//
// Chain detection ("rolling probe", an alpha-shape of the weighted disks): a probe disk of
// radius r_p rolls counter-clockwise around the outside of the assembly, always touching one
// pivot particle, until it touches the next one. The pivots visited form the chain (body on the
// left, closed). Gaps narrower than 2r_p are bridged, so fluid does not enter pores; wider gaps
// are entered. Components: particles are grouped by "probe-connectivity" (centre distance <
// R_A + R_B + 2r_p); every component with at least min_particles particles gets its own chain
// (a separated fragment is pressurised on its own), smaller components (loose grains) are
// dropped and carry no pressure.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace drillsim::dem {

struct SurfaceChainParams {
  double probe_radius_m = 0.0;     ///< r_p; > 0 (PressureBoundaryParams: 0 = mean radius)
  std::size_t min_particles = 8;   ///< smaller components get no chain
};

/// Closed chain of particle indices, counter-clockwise (specimen on the left of each segment
/// particles[k] → particles[k+1 mod n]). A particle may appear more than once (a one-particle
/// wide neck is walked out and back).
struct SurfaceChain {
  std::vector<std::uint32_t> particles;
};

/// Detect the outer surface chains of the disks (x, y, r). include (optional, same size) limits
/// the detection to the particles with include[i] != 0. Chains are ordered by their lowest
/// particle index; each starts at its component's lowest particle (min y, then min x).
std::vector<SurfaceChain> detect_surface_chains(std::span<const double> x, std::span<const double> y,
                                                std::span<const double> r, const SurfaceChainParams& p,
                                                std::span<const std::uint8_t> include = {});

/// Axis-aligned box [xmin, xmax] × [ymin, ymax] [m].
struct Box {
  double xmin, xmax, ymin, ymax;
  bool contains(double x, double y) const { return x >= xmin && x <= xmax && y >= ymin && y <= ymax; }
};

/// Sides of the specimen by the outward normal of a segment (its dominant component).
enum PressureSide : unsigned { kSideLeft = 1, kSideRight = 2, kSideBottom = 4, kSideTop = 8, kAllSides = 15 };

struct PressureBoundaryParams {
  double pressure_Pa = 0.0;          ///< p ≥ 0 (3000 psi = 20.68 MPa)
  double probe_radius_m = 0.0;       ///< r_p; 0 = mean particle radius
  std::size_t redetect_every = 100;  ///< steps between chain detections; ≥ 1
  std::size_t min_chain_particles = 8;
  /// Dry contact: no pressure on a segment with a particle touching one of these walls.
  std::vector<std::size_t> dry_walls;
  /// No pressure on segments whose midpoint lies in one of these boxes.
  std::vector<Box> excluded_regions;
  unsigned sides = kAllSides;        ///< PressureSide bits that carry pressure
  int group = -1;                    ///< ≥ 0: detect chains over this particle group only
  void validate(const std::string& prefix = "pressure.") const;
};

}  // namespace drillsim::dem
