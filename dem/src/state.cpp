// Checkpoints of the engine and of a cutting run as plain binary blobs (state_io.hpp). Every
// member that changes while a run steps is written, caches and dirty flags included, so that a
// restored run takes the same floating-point path as the one that was saved (bitwise;
// tests/dem/test_state.cpp). A new member of Simulation::Impl or CuttingRun must be added here.
#include "drillsim/dem/cutting.hpp"
#include "drillsim/dem/state_io.hpp"
#include "impl.hpp"

#include <istream>
#include <ostream>

namespace drillsim::dem {

namespace {
constexpr std::uint32_t kSimVersion = 1, kCutVersion = 1;

// Member lists are shared by the writer and the reader (transfer, state_io.hpp).
template <class IO, class W>
void io_wall_law(IO& io, W& l) {
  transfer(io, l.modulus_Pa, l.stiffness_ratio, l.friction, l.damping_normal_ratio, l.damping_shear_ratio, l.elastoplastic,
         l.yield_overlap_m, l.hardening_ratio);
}

// Vectors of structs: the count, then each element's members.
template <class IO, class V, class F>
void io_structs(IO& io, V& v, F&& each) {
  if constexpr (std::is_same_v<IO, StateWriter>) {
    io.template put<std::uint64_t>(v.size());
    for (auto& x : v) each(x);
  } else {
    const std::uint64_t n = io.template get<std::uint64_t>();
    if (n > io.left()) throw StateError("saved state: a count of " + std::to_string(n) + " runs past its end");
    v.clear();
    v.resize(static_cast<std::size_t>(n));
    for (auto& x : v) each(x);
  }
}

template <class IO, class S>
void io_specimen(IO& io, S& s) {
  transfer(io, s.x, s.y, s.radius, s.theta, s.density, s.vx, s.vy, s.omega, s.flags, s.group);
  io_structs(io, s.bonds, [&](auto& b) { transfer(io, b.i, b.j, b.sigma_c_Pa, b.tau_c_Pa, b.state.fn_N, b.state.fs_N, b.state.m_Nm, b.intact); });
  io_structs(io, s.contacts, [&](auto& c) { transfer(io, c.i, c.j, c.fs_N, c.delta_max_m, c.moment_N_m); });
}

template <class IO, class C>
void io_counters(IO& io, C& c) {
  transfer(io, c.steps, c.particle_steps, c.contact_updates, c.rebuilds, c.chain_detections);
}

template <class IO, class M>
void io_impl(IO& io, M& m) {
  auto& p = m.p;
  io.tag("particles");
  transfer(io, p.x, p.y, p.vx, p.vy, p.theta, p.omega, p.radius, p.density, p.mass, p.inertia, p.fx, p.fy, p.torque, p.ext_fx,
         p.ext_fy, p.ext_torque, p.flags, p.group);
  transfer(io, m.invm, m.invI, m.uid, m.next_uid, m.bonds_dropped, m.xref, m.yref, m.rref);
  io.tag("contacts");
  auto& c = m.c;
  transfer(io, c.i, c.j, c.fs, c.dmax, c.mr, c.fnp, c.delta, c.kr, c.fx, c.fy, c.ti, c.tj, c.fn, c.ft, c.e_fric, c.e_visc, c.e_plast,
         c.bond, c.kn, c.sq);
  io.tag("bonds");
  auto& b = m.b;
  transfer(io, b.i, b.j);
  io_structs(io, b.geo, [&](auto& g) {
    transfer(io, g.radius_m, g.area_m2, g.inertia_m4, g.kn_area_N_m, g.ks_area_N_m, g.kn_inertia_Nm, g.inv_area_m2,
           g.radius_over_inertia_m3);
  });
  io_structs(io, b.st, [&](auto& s) { transfer(io, s.fn_N, s.fs_N, s.m_Nm); });
  transfer(io, b.sigma_c, b.tau_c, b.sigma, b.tau, b.intact, b.broke, b.fx, b.fy, b.ti, b.tj, b.e_visc, b.cn, b.cs, b.orphan);
  io.tag("wall contacts");
  auto& w = m.wc;
  transfer(io, w.p, w.w, w.f, w.fs, w.dmax, w.fnp, w.delta, w.fx, w.fy, w.tq, w.cx, w.cy, w.power, w.e_fric, w.e_visc, w.e_plast,
         w.active);
  io.tag("walls");
  io_structs(io, m.walls, [&](auto& W) {
    transfer(io, W.line, W.enabled, W.px, W.py, W.nx, W.ny, W.lx, W.ly, W.wx, W.wy, W.closed, W.pivot_x, W.pivot_y, W.angle,
           W.extent, W.vx, W.vy, W.omega);
    io_wall_law(io, W.law);
    transfer(io, W.kn, W.ks, W.moved, W.load.fx_N, W.load.fy_N, W.load.moment_N_m, W.load.work_J, W.load.contacts);
  });
  io.tag("csr");
  transfer(io, m.c_off, m.c_ent, m.b_off, m.b_ent, m.w_off, m.o_off, m.o_ent);
  transfer(io, m.bonds_csr_dirty, m.bond_map_dirty, m.pair_constants_dirty, m.need_rebuild, m.forces_valid, m.crit_dirty, m.crit,
         m.crit_roll, m.sub);
  io.tag("rolling");
  transfer(io, m.troll, m.tdamp, m.wbar, m.rk, m.ri, m.rj, m.rkr, m.rmr, m.rwork, m.npack, m.packed, m.troll_dirty);
  io.tag("time");
  transfer(io, m.dt, m.hinc, m.time, m.skin, m.growth, m.tensile_scale, m.yield_overlap, m.prm.time_step_s);
  io_counters(io, m.counters);
  io_structs(io, m.breaks, [&](auto& x) { transfer(io, x.time_s, x.x_m, x.y_m, x.mode, x.bond, x.sigma_Pa, x.tau_Pa, x.energy_J); });
  auto& e = m.acc;
  transfer(io, e.kinetic_translation, e.kinetic_rotation, e.contact_elastic, e.bond_elastic, e.wall_elastic, e.gravity_potential,
         e.work_walls, e.work_pressure, e.work_external, e.dissipated_friction, e.dissipated_viscous, e.dissipated_local,
         e.dissipated_plastic, e.dissipated_bonds);
  io.tag("pressure");
  auto& pb = m.pb;
  transfer(io, m.pressure_on, pb.pressure_Pa, pb.probe_radius_m, pb.redetect_every, pb.min_chain_particles, pb.dry_walls);
  io_structs(io, pb.excluded_regions, [&](auto& x) { transfer(io, x.xmin, x.xmax, x.ymin, x.ymax); });
  transfer(io, pb.sides, pb.group);
  io_structs(io, m.chains, [&](auto& ch) { transfer(io, ch.particles); });
  transfer(io, m.steps_since_detect, m.chains_valid, m.pfx, m.pfy, m.psxx, m.psxy, m.psyx, m.psyy, m.dry, m.wall_dry);
  io.tag("end engine");
}
}  // namespace

void Simulation::save_state(std::ostream& os) const {
  StateWriter w(os);
  w.tag("drillsim dem engine");
  w.put(kSimVersion);
  w.put(impl_->prm.seed);
  w.put(impl_->prm.time_step_factor);
  io_impl(w, *impl_);
  if (!w.good()) throw StateError("saving the DEM engine's state failed (stream error)");
}

void Simulation::load_state(std::istream& is) {
  StateReader r(is);
  r.tag("drillsim dem engine");
  r.expect("format version", kSimVersion);
  r.expect("engine seed", impl_->prm.seed);
  r.expect("time-step factor", impl_->prm.time_step_factor);
  Impl m(impl_->prm);
  io_impl(r, m);
  m.threads_requested = impl_->threads_requested;
  m.threads = impl_->threads;
  *impl_ = std::move(m);
  impl_->wkin = nullptr;  // set by the next force evaluation
}

// ── the cutting run ──

struct StateAccess {
  template <class IO, class S>
  static void servo(IO& io, S& s) {
    auto& g = s.g_;
    transfer(io, g.kp, g.ki, g.kd, g.filter_time_s, g.max_speed_m_s, g.reference_speed_m_s);
    transfer(io, s.filtered_, s.integral_, s.output_, s.slow_error_, s.started_, s.saturated_);
  }
  template <class IO, class F>
  static void field_grid(IO& io, F& f) {
    auto& g = f.g_;
    transfer(io, g.enabled, g.x_min_m, g.x_max_m, g.y_min_m, g.y_max_m, g.nx, g.ny, g.sample_every);
    transfer(io, f.samples_, f.fn_, f.vr_, f.npair_, f.sxx_, f.syy_, f.sxy_, f.npart_);
  }
};

namespace {
template <class IO, class P>
void io_profile(IO& io, P& p) {
  transfer(io, p.x_m, p.y_m, p.face_segment, p.chamfer_segment, p.flat_segment, p.wear_height_m);
}
template <class IO, class S>
void io_series(IO& io, S& s) {
  transfer(io, s.time_s, s.travel_m, s.tip_x_m, s.tip_y_m, s.depth_m, s.speed_m_s, s.vy_m_s, s.ft_N_m, s.fn_N_m, s.target_N_m,
         s.contacts, s.broken_tension, s.broken_shear, s.particles);
}
template <class IO, class D>
void io_domain(IO& io, D& d) {
  transfer(io, d.particles_start, d.particles_end, d.particles_max, d.mass_start_kg, d.mass_end_kg, d.recycled_tiles,
         d.added_particles, d.join_bonds, d.added_mass_kg, d.deleted_slabs, d.deleted_particles, d.deleted_mass_kg,
         d.removed_particles, d.removed_clusters, d.removed_mass_kg, d.fragment_histogram, d.tile_join_x_m,
         d.tile_top_offset_m, d.bulk_bonds_per_m, d.join_bonds_per_m, d.ribbons, d.ribbon_bonds, d.join_generated);
}
}  // namespace

// The members in declaration order (cutting.hpp); p_ and sim_ are handled by the callers.
#define DRILLSIM_CUTTING_RUN_MEMBERS(io, r)                                                                                  \
  io_profile(io, r.profile_);                                                                                                \
  StateAccess::servo(io, r.servo_);                                                                                          \
  StateAccess::field_grid(io, r.fields_);                                                                                    \
  transfer(io, r.cutter_, r.right_, r.bottom_, r.y_top_, r.x_left_, r.x_right_, r.y_bottom_, r.d_mean_, r.r_max_, r.x0_, r.y0_,   \
         r.t0_, r.tip_x_, r.tip_y_, r.v_, r.vy_, r.ft_, r.fn_, r.target_, r.base_dp_, r.rate_v_, r.rate_f_.tensile_strength_scale, \
         r.rate_f_.yield_overlap_m, r.mode_, r.ramp_left_, r.ramp_vy_);                                                      \
  transfer(io, r.in_sample_, r.s_ft_, r.s_fn_, r.s_depth_, r.s_v_, r.s_vy_, r.s_contacts_, r.field_count_, r.first_contact_travel_, \
         r.breaks0_, r.breaks_seen_, r.n_tension_, r.n_shear_);                                                              \
  io_counters(io, r.counters0_);                                                                                             \
  transfer(io, r.settle_steps_, r.clamped_, r.bonded_at_start_, r.in_cut_layer_, r.warnings_);                                 \
  io.tag("series");                                                                                                          \
  io_series(io, r.series_);                                                                                                  \
  io.tag("domain");                                                                                                          \
  io_domain(io, r.domain_);                                                                                                  \
  io_structs(io, r.removals_, [&](auto& e) { transfer(io, e.time_s, e.travel_m, e.particles, e.clusters, e.mass_kg, e.recycled); }); \
  transfer(io, r.since_check_, r.check_every_, r.cut_up_m_, r.cut_behind_m_, r.behind_m_, r.ahead_m_, r.x_delete_, r.tiles_made_, \
         r.bond_wait_, r.generated_joins_, r.bonded_joins_, r.x_right_start_);                                              \
  io.tag("ribbon");                                                                                                          \
  io_specimen(io, r.ribbon_);                                                                                                \
  transfer(io, r.ribbon_used_, r.ribbon_uid_, r.frozen_ids_, r.ribbon_cut_, r.ribbon_end_, r.tile_first_id_, r.tile_pending_,    \
         r.top_offset_sum_, r.clamped_flag_);                                                                                \
  io.tag("end cutting run")

void CuttingRun::save_state(std::ostream& os) const {
  if (rec_ft_) throw StateError("CuttingRun::save_state inside an interval");
  StateWriter w(os);
  w.tag("drillsim dem cutting run");
  w.put(kCutVersion);
  w.put(p_.sim.seed);
  w.put(p_.conveyor.tile.seed);
  const CuttingRun& r = *this;
  DRILLSIM_CUTTING_RUN_MEMBERS(w, r);
  if (!w.good()) throw StateError("saving the cutting run's state failed (stream error)");
  sim_.save_state(os);
}

CuttingRun::CuttingRun(const CuttingParams& p, RestoreTag)
    : p_(p), sim_(p.sim), servo_(p.servo.at_speed(p.speed.value())), fields_(p.fields.enabled ? p.fields : FieldGridParams{}) {
  p_.validate();
}

CuttingRun CuttingRun::restore(const CuttingParams& p, std::istream& is) {
  CuttingRun r(p, RestoreTag{});
  StateReader rd(is);
  rd.tag("drillsim dem cutting run");
  rd.expect("format version", kCutVersion);
  rd.expect("engine seed", p.sim.seed);
  rd.expect("tile seed", p.conveyor.tile.seed);
  DRILLSIM_CUTTING_RUN_MEMBERS(rd, r);
  r.sim_.load_state(is);
  return r;
}

#undef DRILLSIM_CUTTING_RUN_MEMBERS

}  // namespace drillsim::dem
