#pragma once
// The DEM engine: 2D disks, persistent contact list with history, cell-list neighbour search
// with a Verlet skin, velocity-Verlet integration of the seed's Eq. (1), walls, parallel bonds,
// the pressure boundary, energy bookkeeping and outputs.
//
// Determinism: forces are computed per contact (in parallel) into per-contact arrays and then
// summed per particle in a fixed order (CSR of each particle's contacts by contact index), the
// neighbour list is sorted, and every random draw depends only on (seed, indices). Results are
// bitwise identical for any thread count.
#include "drillsim/dem/laws.hpp"
#include "drillsim/dem/particles.hpp"
#include "drillsim/dem/pressure.hpp"
#include "drillsim/dem/specimen.hpp"
#include "drillsim/dem/stress.hpp"
#include "drillsim/dem/walls.hpp"

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <vector>

namespace drillsim::dem {

struct SimulationParams {
  ContactModel contact;
  double gravity_x_m_s2 = 0.0, gravity_y_m_s2 = 0.0;
  /// Δt [s]; 0 = time_step_factor × critical_time_step(). A value above the critical step is
  /// refused (ParameterError).
  double time_step_s = 0.0;
  double time_step_factor = 0.2;  ///< f in (0, 1]
  /// Sub-steps of the Tergeist rolling springs per step (multiple time stepping, r-RESPA:
  /// Tuckerman, Berne & Martyna 1992). The rolling spring k_r = M̃/α_f is ~20× stiffer than any
  /// other rotational spring and would set Δt alone; with sub-steps the rotations and rolling
  /// moments advance at Δt/n between half kicks of the other forces at Δt, and Δt is f × the
  /// critical step of everything but the rolling springs (docs/PERFORMANCE.md).
  /// 0 = automatic (n = ⌈Δt/(f × critical step with the rolling springs)⌉, so every sub-step is
  /// as stable as the single-rate step), 1 = single rate (Δt from the rolling springs too),
  /// n ≥ 2 = n sub-steps. Only the Tergeist model is sub-stepped. 0..64.
  int rolling_substeps = 0;
  double skin_ratio = 0.25;       ///< Verlet skin / max radius; > 0
  int threads = 1;                ///< ≥ 1
  /// Fewer particles than this run on one thread whatever `threads` says: below it the
  /// parallel regions cost more than they save (docs/PERFORMANCE.md). The result is the same.
  std::size_t parallel_min_particles = 4000;
  std::uint64_t seed = 1;         ///< bond strengths and per-contact α_f
  bool track_energy = true;       ///< dissipation/work bookkeeping (costs a little per contact)
  void validate() const;
  /// The case-facing table of the numerics (docs/DESIGN.md §7); the contact model, gravity,
  /// seed and bookkeeping switches are not in it.
  static const params::Descriptor<SimulationParams>& descriptor();
};

/// Energy account [J]. balance() = kinetic + elastic + potential + dissipated − work_in stays
/// constant (at its initial value) up to the integration error.
struct Energy {
  double kinetic_translation = 0.0, kinetic_rotation = 0.0;
  double contact_elastic = 0.0;  ///< particle contacts: normal, tangential, rolling springs
  double bond_elastic = 0.0;     ///< intact parallel bonds
  double wall_elastic = 0.0;     ///< wall contacts
  double gravity_potential = 0.0;  ///< −Σ m g·x
  double work_walls = 0.0, work_pressure = 0.0, work_external = 0.0;  ///< done on the particles
  double dissipated_friction = 0.0;  ///< Coulomb slip (particles and walls)
  double dissipated_viscous = 0.0;   ///< dashpots
  double dissipated_local = 0.0;     ///< local non-viscous damping
  double dissipated_plastic = 0.0;   ///< elastoplastic normal and rolling plasticity
  double dissipated_bonds = 0.0;     ///< elastic energy released by bond breaks
  double kinetic() const { return kinetic_translation + kinetic_rotation; }
  double elastic() const { return contact_elastic + bond_elastic + wall_elastic; }
  double dissipated() const {
    return dissipated_friction + dissipated_viscous + dissipated_local + dissipated_plastic + dissipated_bonds;
  }
  double work_in() const { return work_walls + work_pressure + work_external; }
  double balance() const { return kinetic() + elastic() + gravity_potential + dissipated() - work_in(); }
};

/// Cost counters for reports and benchmarks.
struct Counters {
  std::uint64_t steps = 0;
  std::uint64_t particle_steps = 0;   ///< Σ particles per step
  std::uint64_t contact_updates = 0;  ///< Σ particle pairs + wall pairs + bonds evaluated
  std::uint64_t rebuilds = 0;         ///< neighbour-list rebuilds
  std::uint64_t chain_detections = 0;
};

/// One particle pair in the neighbour list, with the last evaluated force.
struct ContactRecord {
  std::uint32_t i, j;
  bool touching;            ///< overlap > 0
  double overlap_m;
  double fn_N, fs_N;        ///< normal (compression positive, incl. dashpot), tangential
  double fx_N, fy_N;        ///< total contact force on j (−force on i); excludes bonds
  double cx_m, cy_m;        ///< contact point
  double branch_x_m, branch_y_m;  ///< x_j − x_i
  double rolling_moment_N_m;
};

struct BondRecord {
  std::uint32_t i, j;
  bool intact;
  BondState state;
  double sigma_Pa, tau_Pa;        ///< last peak stresses (σ tension positive)
  double sigma_c_Pa, tau_c_Pa;    ///< strengths (σ_c before the rate scale)
  double stress_ratio;            ///< max(σ̄/σ_c,eff, τ̄/τ_c) ∈ [0, 1) while intact
};

/// A recorded bond failure (the only path that breaks a bond).
struct BondBreak {
  double time_s;
  double x_m, y_m;       ///< bond centre (contact point)
  BreakMode mode;
  std::size_t bond;      ///< index in bonds()
  double sigma_Pa, tau_Pa;
  double energy_J;       ///< elastic energy the bond held
};

class Simulation {
 public:
  explicit Simulation(const SimulationParams& params);
  ~Simulation();
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  const SimulationParams& params() const;

  // ── particles ──
  /// Add a disk at rest; returns its index. Throws ParameterError for radius ≤ 0, density ≤ 0.
  std::size_t add_particle(double x_m, double y_m, double radius_m, double density_kg_m3,
                           std::uint8_t flags = 0, int group = 0);
  /// Append a stored specimen (particles, bonds, contact history); returns the first index.
  std::size_t add_specimen(const Specimen& s);
  /// The whole current state as a Specimen (for storage and reuse).
  Specimen specimen() const;
  const Particles& particles() const;
  std::size_t size() const;
  void set_position(std::size_t i, double x_m, double y_m);
  void set_velocity(std::size_t i, double vx_m_s, double vy_m_s, double omega_rad_s);
  void set_radius(std::size_t i, double radius_m);  ///< mass and inertia follow
  void set_flags(std::size_t i, std::uint8_t flags);
  void set_group(std::size_t i, int group);
  void set_external_load(std::size_t i, double fx_N, double fy_N, double torque_N_m);
  /// Remove the particles with remove[i] != 0 (remove.size() == size()). The others keep their
  /// order and are renumbered 0..n'−1; their contact history, bonds, wall contacts and
  /// per-pair α_f survive (pairs are keyed by the particles' ids, not their indices), and
  /// contacts, bonds and wall contacts of removed particles are dropped. Forces are
  /// re-evaluated at the next step without advancing any spring. Returns the old → new index
  /// map (kRemoved for removed particles). The energy account does not follow what leaves:
  /// balance() is not conserved across a removal.
  std::vector<std::uint32_t> remove_particles(const std::vector<std::uint8_t>& remove);
  static constexpr std::uint32_t kRemoved = 0xFFFFFFFFu;
  /// Persistent id of particle i: its index at insertion counted over the whole run (ids are
  /// never reused), so the per-pair random draws follow the particles through removals.
  std::uint64_t particle_id(std::size_t i) const;

  // ── walls ──
  std::size_t add_wall(const LineWall& w);  ///< returns the wall id
  std::size_t add_wall(const MeshWall& w);
  std::size_t wall_count() const;
  /// Prescribed motion (ω ignored for line walls).
  void set_wall_motion(std::size_t id, double vx_m_s, double vy_m_s, double omega_rad_s = 0.0);
  void set_wall_enabled(std::size_t id, bool enabled);
  /// Put line wall `id` through (px, py) (its normal kept); contacts re-found at the next step.
  void move_line_wall(std::size_t id, double px_m, double py_m);
  /// Current geometry: line → {px, py, nx, ny}; mesh → x0, y0, x1, y1, ... (world).
  std::vector<double> wall_geometry(std::size_t id) const;
  WallLoad wall_load(std::size_t id) const;

  // ── bonds ──
  /// Install parallel bonds between every not yet bonded pair whose gap is below
  /// bond.install_gap_ratio·min(R_A,R_B) (touching pairs included); strengths drawn in pair
  /// order from the seed. Returns the number installed. Requires contact.bond.enabled.
  std::size_t install_bonds();
  /// install_bonds restricted to pairs across a join: one particle below index `first`, the
  /// other at or above it (a tile of fresh rock appended at `first`). Same gap rule and strength
  /// distributions as install_bonds.
  std::size_t install_bonds_across(std::size_t first);
  /// Bonds across a join with a target count: of the not yet bonded pairs across it (one index
  /// below `first`, one at or above) whose gap is below max_gap_ratio·min(R_A, R_B), the
  /// max_count with the smallest gaps, in pair order with the bulk's strength distributions.
  /// A bond over a gap is installed at its current length (stress-free, as every bond).
  std::size_t install_bonds_across(std::size_t first, double max_gap_ratio, std::size_t max_count);
  /// One bond with given strengths (σ_c, τ_c > 0), reference state = current geometry.
  std::size_t add_bond(std::size_t i, std::size_t j, double sigma_c_Pa, double tau_c_Pa);
  /// The same with a given state (a bond restored where its reference geometry still holds).
  std::size_t add_bond(std::size_t i, std::size_t j, double sigma_c_Pa, double tau_c_Pa, const BondState& state);
  std::size_t bond_count() const;
  std::size_t intact_bond_count() const;
  std::vector<BondRecord> bonds() const;
  const std::vector<BondBreak>& breaks() const;

  // ── pressure boundary ──
  void set_pressure_boundary(const PressureBoundaryParams& p);
  void clear_pressure_boundary();
  void set_pressure(double pressure_Pa);
  /// Chains of the last detection (detected at the next step if none yet).
  const std::vector<SurfaceChain>& surface_chains() const;
  /// Pressure force on each particle from the last force evaluation [N].
  const std::vector<double>& pressure_fx() const;
  const std::vector<double>& pressure_fy() const;

  // ── rate dependency (set per step by the scene) ──
  void set_bond_tensile_scale(double scale);        ///< σ_c,eff = scale × σ_c; > 0
  void set_yield_overlap(double delta_p_m);         ///< δ_p for particle contacts; > 0
  void apply_rate(const RateFactors& f);
  double bond_tensile_scale() const;                ///< current σ_c,eff/σ_c
  double yield_overlap() const;                     ///< current δ_p of particle contacts [m]

  // ── time ──
  /// min over particles of √(m/k) and √(Θ/k_θ) with the stiffest contact a particle can have
  /// (kₙ ≤ E_c t, bond k̄ₙĀ ≤ Ē λ t, walls, rolling and bending stiffness): Δt must not exceed it.
  /// With rolling sub-steps the rolling springs are left out (they have their own step).
  double critical_time_step() const;
  /// Critical step of the rotations under the rolling springs (with everything else acting on
  /// a rotation): the single-rate limit; equal to critical_time_step() without sub-steps.
  double rolling_critical_time_step() const;
  /// Rolling sub-steps per step in use (1: single rate).
  int rolling_substeps() const;
  /// Throws ParameterError naming the value and the critical limit when dt > critical.
  void set_time_step(double dt_s);
  double time_step() const;
  double time() const;
  /// Advance n steps (velocity Verlet).
  void step(std::size_t n = 1);
  void set_threads(int threads);
  int threads() const;

  // ── outputs ──
  std::vector<ContactRecord> contacts() const;  ///< neighbour pairs (touching or not)
  std::size_t touching_contacts() const;
  double coordination_number() const;   ///< 2·(touching pairs + intact bonds, unique)/N
  Energy energy() const;
  Counters counters() const;
  /// Love–Weber stress per particle with V = πR²t/(1 − porosity).
  std::vector<Stress2> particle_stress(double porosity = 0.0) const;
  /// Σ over particles with centre in the box of Σ f⊗l, divided by the box volume (area × t).
  Stress2 region_stress(const Box& box) const;
  /// Max particle speed [m/s] (for relaxation criteria).
  double max_speed() const;

  // ── checkpoints (state_io.hpp) ──
  /// The whole dynamic state (particles, contacts with their history, bonds, walls, pressure
  /// chains, neighbour list, caches, counters, energy account): a Simulation built with the same
  /// params that loads it continues bitwise as this one would. Not saved: the params (the
  /// caller builds with the same ones; time_step_s, which set_time_step changes, is saved) and
  /// the thread count (results do not depend on it).
  void save_state(std::ostream& os) const;
  /// Replaces this simulation's state; throws StateError when the blob does not read back or
  /// was saved with another seed or time-step factor.
  void load_state(std::istream& is);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace drillsim::dem
