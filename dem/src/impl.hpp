#pragma once
// Internal state of Simulation (not installed API). Struct-of-arrays for particles, contacts,
// bonds and wall contacts; see simulation.hpp for the conventions.
#include "drillsim/dem/simulation.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace drillsim::dem {

/// Effective mass 1/(1/m_A + 1/m_B) of a pair; the smaller mass when both are kinematic.
inline double eff_mass(double invm_a, double invm_b, double ma, double mb) {
  const double s = invm_a + invm_b;
  return s > 0.0 ? 1.0 / s : std::min(ma, mb);
}

struct WallData {
  bool line = true;
  bool enabled = true;
  // line
  double px = 0, py = 0, nx = 0, ny = 1;
  // mesh: vertices relative to the pivot at angle 0, and their current world positions
  std::vector<double> lx, ly, wx, wy;
  bool closed = false;
  double pivot_x = 0, pivot_y = 0, angle = 0;
  double extent = 0;  ///< max distance of a vertex from the pivot
  double vx = 0, vy = 0, omega = 0;
  WallLaw law;
  double kn = 0, ks = 0;
  double moved = 0;  ///< bound on the displacement of any wall point since the last rebuild
  WallLoad load;
  std::size_t vertices() const { return lx.size(); }
  std::size_t segments() const { return closed ? lx.size() : lx.size() - 1; }
  std::size_t features() const { return line ? 1 : 2 * lx.size(); }  ///< 2k vertex, 2k+1 segment
};

/// Particle–particle neighbour pairs (i < j), sorted by (i, j); history survives rebuilds.
struct ContactArrays {
  std::vector<std::uint32_t> i, j;
  // history
  std::vector<double> fs, dmax, mr, fnp, delta;
  std::vector<double> kr;  ///< Tergeist rolling stiffness M̃/α_f per pair
  // last evaluation: force on j (fx, fy), torques on i and j, normal/tangential totals
  std::vector<double> fx, fy, ti, tj, fn, ft;
  std::vector<double> e_fric, e_visc, e_plast;  ///< energy increments of the last step
  /// Intact bond of the pair (index into BondArrays), or kNoBond: a bonded pair is evaluated
  /// once, contact and bond sharing its geometry.
  std::vector<std::uint32_t> bond;
  std::vector<double> kn, sq;  ///< kₙ and √(m_eff kₙ) of the pair (refresh_pair_constants)
  std::size_t size() const { return i.size(); }
};
inline constexpr std::uint32_t kNoBond = 0xFFFFFFFFu;

struct BondArrays {
  std::vector<std::uint32_t> i, j;
  std::vector<BondGeometry> geo;
  std::vector<BondState> st;
  std::vector<double> sigma_c, tau_c;
  std::vector<double> sigma, tau;  ///< peak stresses at failure (intact bonds: from the state)
  std::vector<std::uint8_t> intact, broke;  ///< broke: 0, 1 tension, 2 shear (this step)
  std::vector<double> fx, fy, ti, tj, e_visc;
  std::vector<double> cn, cs;  ///< dashpot coefficients −2ζ√(m_eff k̄ₙĀ) (normal), ·1/√κ̄ (shear)
  /// Intact bonds whose pair is not in the neighbour list, or stored with i > j: evaluated on
  /// their own (all others with their contact, in contact_kernel).
  std::vector<std::uint32_t> orphan;
  std::size_t size() const { return i.size(); }
};

struct WallContactArrays {
  std::vector<std::uint32_t> p, w, f;
  std::vector<double> fs, dmax, fnp, delta;
  std::vector<double> fx, fy, tq, cx, cy;  ///< force and torque on the particle, contact point
  std::vector<double> power;               ///< F · v_wall (work rate of the wall)
  std::vector<double> e_fric, e_visc, e_plast;
  std::vector<std::uint8_t> active;
  std::size_t size() const { return p.size(); }
};

struct Simulation::Impl {
  SimulationParams prm;
  Particles p;
  std::vector<double> invm, invI;  ///< 0 for kinematic particles / held rotation
  std::vector<std::uint64_t> uid;  ///< persistent particle ids (Simulation::particle_id)
  std::uint64_t next_uid = 0;
  /// Bonds dropped by remove_particles: the strength stream of install_bonds is seeded by
  /// bonds ever made (size + dropped), so it never repeats after removals (= size without).
  std::uint64_t bonds_dropped = 0;
  std::vector<double> xref, yref, rref;  ///< at the last rebuild
  ContactArrays c;
  BondArrays b;
  WallContactArrays wc;
  std::vector<WallData> walls;
  // CSR of each particle's contacts and bonds: entry = index << 1 | (particle is j)
  std::vector<std::uint32_t> c_off, c_ent, b_off, b_ent, w_off;
  std::vector<std::uint32_t> o_off, o_ent;  ///< CSR of the orphan bonds (entry = orphan position)
  bool bonds_csr_dirty = true;
  bool bond_map_dirty = true;  ///< contact → bond map, orphans and bond dashpot coefficients
  bool pair_constants_dirty = true;  ///< the contacts' kₙ and dashpot roots (radii, masses)
  bool need_rebuild = true;
  bool forces_valid = false;
  bool crit_dirty = true;
  double crit = 0.0;       ///< critical step (without the rolling springs when sub-stepped)
  double crit_roll = 0.0;  ///< critical step with every spring (the single-rate limit)
  int sub = 1;             ///< rolling sub-steps per step (1: single rate)
  // Rolling sub-steps (sub > 1): rolling torque and local-damping torque of each particle at
  // the last sub-step, the mean angular velocity over the step the other forces see, and the
  // touching pairs packed for the sub-steps (contact index, particles, k_r, Mᵖ, plastic work).
  std::vector<double> troll, tdamp, wbar;
  std::vector<std::uint32_t> rk, ri, rj;
  std::vector<double> rkr, rmr, rwork;
  std::size_t npack = 0;  ///< pairs packed by the serial contact kernel
  bool packed = false;    ///< the last contact kernel packed them (rolling_pack only trims)
  bool troll_dirty = true;
  /// Angular velocities the pair and wall kernels use for increments over the step: p.omega
  /// (single rate: the mid-step value) or wbar (the mean over the sub-steps).
  const double* wkin = nullptr;
  double dt = 0.0;
  double hinc = 0.0;  ///< increment interval of this force evaluation: dt in a step, 0 at set-up
  double time = 0.0;
  double skin = 0.0;
  double growth = 0.0;  ///< largest radius increase since the last rebuild [m]
  double tensile_scale = 1.0;
  double yield_overlap = 0.0;
  int threads_requested = 1;
  int threads = 1;  ///< used by this step: threads_requested, or 1 for a small system
  Counters counters;
  std::vector<BondBreak> breaks;
  Energy acc;  ///< cumulative work and dissipation terms
  // pressure boundary
  bool pressure_on = false;
  PressureBoundaryParams pb;
  std::vector<SurfaceChain> chains;
  std::size_t steps_since_detect = 0;
  bool chains_valid = false;
  std::vector<double> pfx, pfy;
  std::vector<double> psxx, psxy, psyx, psyy;  ///< Σ f⊗l of the pressure forces per particle
  std::vector<std::uint8_t> dry;  ///< particle touches a dry wall
  std::vector<std::uint8_t> wall_dry;  ///< per wall

  explicit Impl(const SimulationParams& s);
  void update_mass(std::size_t i);
  void ensure_ready();
  void recompute_critical();
  void rebuild();
  void build_wall_candidates();
  void build_csr();
  void build_bond_csr();
  void build_bond_map();
  void refresh_pair_constants();
  /// Kinematics of pair (i, j) along n from i to j, shared by its contact and its bond.
  struct PairKin {
    double nx, ny;  ///< unit normal i → j
    double aA, aB;  ///< lever arms to the contact point
    double vn, vt;  ///< relative normal (> 0 separating) and tangential velocity
    double dw;      ///< ω_j − ω_i
  };
  /// Parallel bond k of a pair with kinematics q over the increment hinc: the force on j and
  /// both torques, stored in the bond's slots; false (and nothing stored but zeros) when the
  /// bond is broken or fails now (marked for the break path).
  bool bond_pair(std::uint32_t k, const PairKin& q, double& fx, double& fy, double& ti, double& tj);
  void compute_forces();
  void contacts_forces(bool scatter);
  /// Rolling sub-steps: pack the touching pairs' rolling springs and sum their torques into
  /// troll (after each force evaluation); advance them by the relative rotation over h and sum
  /// again (each sub-step); write the moments back to the contacts (before the next evaluation).
  void rolling_pack();
  void rolling_advance(double h, bool energy);
  void rolling_unpack();
  void rolling_torques();
  void step_multirate();
  void bonds_forces(bool scatter);
  void walls_forces();
  void pressure_forces();
  void init_forces();
  void scatter_walls();
  void reduce_forces(bool gather);
  void move_walls(double h);
  void detect_chains();
  double max_radius() const;
  /// Geometry of wall contact k: returns false when the feature is not in contact.
  bool wall_geometry(std::size_t k, double& nx, double& ny, double& delta, double& qx, double& qy,
                     double& vwx, double& vwy) const;
  template <unsigned F>
  void contact_kernel(std::size_t c0, std::size_t c1);
  /// The first terms of particle i's force sum, shared by both paths so that they add the
  /// same terms in the same order: external load, gravity, then the pressure boundary.
  void start_sum(std::size_t i, double& fx, double& fy, double& tq) const {
    fx = p.ext_fx[i] + p.mass[i] * prm.gravity_x_m_s2;
    fy = p.ext_fy[i] + p.mass[i] * prm.gravity_y_m_s2;
    tq = p.ext_torque[i];
    if (pressure_on) {
      fx += pfx[i];
      fy += pfy[i];
    }
  }
  /// Serial path: add a pair force (on j; −f on i) and the torques to the particle sums, in
  /// the same order and with the same operations as the per-particle gather.
  void scatter_pair(std::uint32_t i, std::uint32_t j, double fx, double fy, double ti, double tj) {
    p.fx[i] -= fx;
    p.fy[i] -= fy;
    p.torque[i] += ti;
    p.fx[j] += fx;
    p.fy[j] += fy;
    p.torque[j] += tj;
  }
};

}  // namespace drillsim::dem
