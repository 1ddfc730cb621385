// The steady-state cutting domain (cutting.hpp: CuttingsRemovalParams, ConveyorParams;
// docs/STEADY_CUTTING.md): cuttings removal, fresh tiles ahead of the cutter, slabs deleted
// behind it, and their bookkeeping.
#include "drillsim/dem/cutting.hpp"

#include "drillsim/dem/error.hpp"
#include "drillsim/dem/random.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace drillsim::dem {

const params::Descriptor<CuttingsRemovalParams>& CuttingsRemovalParams::descriptor() {
  using P = CuttingsRemovalParams;
  const P d0;
  static const params::Descriptor<P> d{
      "cuttings.",
      {params::boolean<&P::enabled>("cuttings_removal", d0.enabled,
                                    "remove separated clusters (no intact-bond path to the block) once they rise "
                                    "cuttings_height_m above the top surface or lie cuttings_behind_m behind the cutter in "
                                    "the groove")
           .named("enabled"),
       params::real<&P::height_above_surface_m>("cuttings_height_m", "m", d0.height_above_surface_m, 0, 1,
                                                "cuttings removal: height above the top surface (0 = one DOC)")
           .named("height_above_surface_m"),
       params::real<&P::distance_behind_m>(
           "cuttings_behind_m", "m", d0.distance_behind_m, 0, 1,
           "cuttings removal: distance behind the cutter's rear at the surface (0 = two grain diameters)")
           .named("distance_behind_m"),
       params::integer<&P::check_every>("cuttings_check_every_steps", static_cast<long>(d0.check_every), 0, 100000000,
                                        "steps between removal and recycling checks (0 = sample_every_steps)")
           .named("check_every")}};
  return d;
}

const params::Descriptor<ConveyorParams>& ConveyorParams::descriptor() {
  using P = ConveyorParams;
  const P d0;
  static const params::Descriptor<P> d{
      "conveyor.",
      {params::real<&P::tile_length_m>("conveyor_tile_m", "m", d0.tile_length_m, 0, 1,
                                       "conveyor: length of a fresh tile (>= 4 grain diameters)")
           .named("tile_length_m"),
       params::real<&P::ribbon_length_m>(
           "conveyor_ribbon_m", "m", d0.ribbon_length_m, 0, 10,
           "conveyor: tiles are cut in order from generated ribbons this long (>= 2 tiles); one generated join per ribbon")
           .named("ribbon_length_m"),
       params::real<&P::behind_m>("conveyor_behind_m", "m", d0.behind_m, 0, 1,
                                  "conveyor: rock kept behind the tip (0 = max(3 DOC, 8 grain diameters))")
           .named("behind_m"),
       params::real<&P::ahead_m>("conveyor_ahead_m", "m", d0.ahead_m, 0, 1,
                                 "conveyor: rock kept ahead of the cutter face (0 = specimen width - conveyor_behind_m)")
           .named("ahead_m"),
       params::real<&P::max_growth>("conveyor_max_growth", "-", d0.max_growth, 1.05, 10,
                                    "conveyor: the run stops (failed, results kept) when the grains exceed this x (start + "
                                    "two tiles)")
           .named("max_growth"),
       params::integer<&P::bond_delay_steps>("conveyor_bond_delay_steps", static_cast<long>(d0.bond_delay_steps), 1,
                                             100000000,
                                             "conveyor: steps between placing a tile and bonding it to the block (the "
                                             "pressure closes the join first)")
           .named("bond_delay_steps")}};
  return d;
}

void CuttingsRemovalParams::validate(const std::string& prefix) const {
  check_fields(*this, descriptor(), prefix);
  require_non_negative(prefix + "height_above_surface_m", height_above_surface_m);
  require_non_negative(prefix + "distance_behind_m", distance_behind_m);
}

void ConveyorParams::validate(const std::string& prefix) const {
  check_fields(*this, descriptor(), prefix);
  require_positive(prefix + "tile_length_m", tile_length_m);
  require_non_negative(prefix + "behind_m", behind_m);
  require_non_negative(prefix + "ahead_m", ahead_m);
  if (bond_delay_steps < 1) throw ParameterError(prefix + "bond_delay_steps", 0.0, ">= 1");
  require_range(prefix + "max_growth", max_growth, 1.05, 10.0);
  if (!(join_max_gap_ratio > 0.0 && join_max_gap_ratio <= 0.25))
    throw ParameterError(prefix + "join_max_gap_ratio", join_max_gap_ratio, "(0, 0.25]", "within the neighbour skin");
  if (!(ribbon_length_m >= 2.0 * tile_length_m))
    throw ParameterError(prefix + "ribbon_length_m", ribbon_length_m, ">= 2 tile_length_m = " + std::to_string(2.0 * tile_length_m) + " m");
}


double CuttingRun::domain_mass_kg() const {
  double m = 0.0;
  for (double v : sim_.particles().mass) m += v;
  return m;
}

double CuttingRun::surface_rear_x() const { return tip_x_ + profile_.rear_x_below(std::max(0.0, depth_of_cut_m())); }

void CuttingRun::clamp_edges(std::size_t first) {
  const Particles& q = sim_.particles();
  const double tol = 0.1 * d_mean_;
  clamped_flag_.resize(q.size(), 0);
  // Grains clamped to the right wall before it moved are inside the rock now: free them.
  for (std::size_t i = 0; i < first; ++i) {
    if (!clamped_flag_[i] || q.y[i] - q.radius[i] <= y_bottom_ + tol) continue;
    sim_.set_flags(i, static_cast<std::uint8_t>(q.flags[i] & ~kFixed));
    clamped_flag_[i] = 0;
    --clamped_;
  }
  for (std::size_t i = first; i < q.size(); ++i) {
    if (q.x[i] + q.radius[i] >= x_right_ - tol || q.y[i] - q.radius[i] <= y_bottom_ + tol) {
      sim_.set_velocity(i, 0.0, 0.0, 0.0);
      sim_.set_flags(i, static_cast<std::uint8_t>(q.flags[i] | kFixed));
      clamped_flag_[i] = 1;
      ++clamped_;
    }
  }
}

void CuttingRun::erase(const std::vector<std::uint8_t>& mask) {
  auto keep_aligned = [&](std::vector<std::uint8_t>& v) {
    if (v.size() != mask.size()) return;
    std::size_t o = 0;
    for (std::size_t k = 0; k < v.size(); ++k)
      if (!mask[k]) v[o++] = v[k];
    v.resize(o);
  };
  for (std::size_t k = 0; k < mask.size() && k < clamped_flag_.size(); ++k)
    if (mask[k] && clamped_flag_[k]) --clamped_;
  keep_aligned(bonded_at_start_);
  keep_aligned(in_cut_layer_);
  keep_aligned(clamped_flag_);
  sim_.remove_particles(mask);
}

void CuttingRun::remove_cuttings() {
  const Particles& q = sim_.particles();
  const std::size_t n = q.size();
  const std::vector<std::uint32_t> label = bond_clusters(sim_);
  std::vector<std::uint32_t> count(n, 0);
  std::vector<double> mass(n, 0.0), mx(n, 0.0), my(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t l = label[i];
    ++count[l];
    mass[l] += q.mass[i];
    mx[l] += q.mass[i] * q.x[i];
    my[l] += q.mass[i] * q.y[i];
  }
  const std::uint32_t block = static_cast<std::uint32_t>(std::max_element(count.begin(), count.end()) - count.begin());
  const double y_up = y_top_ + cut_up_m_, x_back = surface_rear_x() - cut_behind_m_;
  // Behind the cutter only what lies in the groove leaves (unbonded rattlers and cracked pieces
  // of the rock under the groove floor stay).
  const double y_groove = y0_ - d_mean_;
  std::vector<std::uint8_t> leave_label(n, 0);
  RemovalEvent ev;
  for (std::size_t l = 0; l < n; ++l) {
    if (count[l] == 0 || l == block) continue;
    const double cx = mx[l] / mass[l], cy = my[l] / mass[l];
    if (cy > y_up || (cx < x_back && cy > y_groove)) {
      leave_label[l] = 1;
      ++ev.clusters;
      const std::size_t bin = static_cast<std::size_t>(std::floor(std::log2(static_cast<double>(count[l]))));
      if (domain_.fragment_histogram.size() <= bin) domain_.fragment_histogram.resize(bin + 1, 0);
      ++domain_.fragment_histogram[bin];
    }
  }
  if (ev.clusters == 0) return;
  std::vector<std::uint8_t> mask(n, 0);
  for (std::size_t i = 0; i < n; ++i) mask[i] = leave_label[label[i]];
  take_out(mask, ev);
  domain_.removed_particles += ev.particles;
  domain_.removed_clusters += ev.clusters;
  domain_.removed_mass_kg += ev.mass_kg;
}

void CuttingRun::delete_slab(double x_cut) {
  const Particles& q = sim_.particles();
  std::vector<std::uint8_t> mask(q.size(), 0);
  for (std::size_t i = 0; i < q.size(); ++i) mask[i] = q.x[i] < x_cut ? 1 : 0;
  RemovalEvent ev;
  ev.recycled = true;
  ev.clusters = 1;
  if (!take_out(mask, ev)) return;
  ++domain_.deleted_slabs;
  domain_.deleted_particles += ev.particles;
  domain_.deleted_mass_kg += ev.mass_kg;
}

bool CuttingRun::take_out(const std::vector<std::uint8_t>& mask, RemovalEvent& ev) {
  const Particles& q = sim_.particles();
  for (std::size_t i = 0; i < mask.size(); ++i)
    if (mask[i]) {
      ++ev.particles;
      ev.mass_kg += q.mass[i];
    }
  if (ev.particles == 0) return false;
  ev.time_s = time_s();
  ev.travel_m = travel_m();
  removals_.push_back(ev);
  erase(mask);
  return true;
}

void CuttingRun::make_ribbon() {
  const ConveyorParams& cv = p_.conveyor;
  SpecimenParams tp = cv.tile;
  // Generated an overlap longer and laid over the block's right face; its grains that overlap a
  // block grain go, so the rest fill the pockets of the face (two flat faces pressed together
  // would leave wide gaps).
  const double overlap = 2.0 * r_max_;
  tp.width_m = cv.ribbon_length_m + overlap;
  tp.seed = hash_pair(cv.tile.seed, 0x711E5ULL, domain_.ribbons);
  tp.threads = 1;
  Specimen t = generate_specimen(tp, p_.sim.contact).specimen;
  double xmin = std::numeric_limits<double>::infinity(), ymin = xmin, xmax = -xmin;
  for (std::size_t i = 0; i < t.size(); ++i) {
    xmin = std::min(xmin, t.x[i] - t.radius[i]);
    xmax = std::max(xmax, t.x[i]);
    ymin = std::min(ymin, t.y[i] - t.radius[i]);
  }
  const double dx = x_right_ - overlap - xmin, dy = y_bottom_ - ymin;
  for (std::size_t i = 0; i < t.size(); ++i) {
    t.x[i] += dx;
    t.y[i] += dy;
  }
  if (!sim_.particles().group.empty()) std::fill(t.group.begin(), t.group.end(), sim_.particles().group.front());
  const Particles& q = sim_.particles();
  std::vector<std::size_t> face;
  for (std::size_t i = 0; i < q.size(); ++i)
    if (q.x[i] + q.radius[i] > x_right_ - overlap - 2.0 * r_max_) face.push_back(i);
  std::vector<std::uint8_t> drop(t.size(), 0);
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t.x[k] - t.radius[k] > x_right_) continue;
    for (std::size_t i : face) {
      const double gx = t.x[k] - q.x[i], gy = t.y[k] - q.y[i], rr = t.radius[k] + q.radius[i];
      if (gx * gx + gy * gy < rr * rr) {
        drop[k] = 1;
        break;
      }
    }
  }
  ribbon_ = specimen_subset(t, drop);
  ribbon_used_.assign(ribbon_.size(), 0);
  ribbon_uid_.assign(ribbon_.size(), 0);
  ribbon_cut_ = x_right_;
  ribbon_end_ = xmax + dx;
  ++domain_.ribbons;
  // Top of the ribbon against the block's (same statistics, so a small random offset).
  const double w = d_mean_;
  const std::size_t nc = std::max<std::size_t>(1, static_cast<std::size_t>((ribbon_end_ - x_right_) / w));
  std::vector<double> top(nc, -std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < ribbon_.size(); ++i) {
    const double c = (ribbon_.x[i] - x_right_) / w;
    if (c < 0) continue;
    const auto ci = std::min(nc - 1, static_cast<std::size_t>(c));
    top[ci] = std::max(top[ci], ribbon_.y[i] + ribbon_.radius[i]);
  }
  double s = 0.0;
  std::size_t m = 0;
  for (double v : top)
    if (std::isfinite(v)) {
      s += v;
      ++m;
    }
  top_offset_sum_ += s / static_cast<double>(std::max<std::size_t>(m, 1)) - y_top_;
  domain_.tile_top_offset_m = top_offset_sum_ / static_cast<double>(domain_.ribbons);
}

std::size_t CuttingRun::index_of_id(std::uint64_t id) const {
  // Ids grow with the index (removal keeps the order): binary search.
  std::size_t lo = 0, hi = sim_.size();
  while (lo < hi) {
    const std::size_t mid = (lo + hi) / 2;
    if (sim_.particle_id(mid) < id) lo = mid + 1;
    else hi = mid;
  }
  return lo < sim_.size() && sim_.particle_id(lo) == id ? lo : static_cast<std::size_t>(-1);
}

std::size_t CuttingRun::place_frozen_tile() {
  const double L = p_.conveyor.tile_length_m;
  // The next tile: the ribbon's grains not yet placed with their centre before the next cut.
  std::vector<std::uint8_t> out(ribbon_.size(), 1);
  std::vector<std::size_t> picked;
  for (std::size_t k = 0; k < ribbon_.size(); ++k)
    if (!ribbon_used_[k] && ribbon_.x[k] < ribbon_cut_ + L) {
      out[k] = 0;
      picked.push_back(k);
    }
  Specimen t = specimen_subset(ribbon_, out);
  t.flags.assign(t.size(), kFixed);  // held at their ribbon positions until released
  t.vx.assign(t.size(), 0.0);
  t.vy.assign(t.size(), 0.0);
  t.omega.assign(t.size(), 0.0);
  const std::size_t first = sim_.size();
  sim_.add_specimen(t);
  const Particles& q = sim_.particles();
  frozen_ids_.clear();
  for (std::size_t a = 0; a < picked.size(); ++a) {
    ribbon_used_[picked[a]] = 1;
    ribbon_uid_[picked[a]] = sim_.particle_id(first + a);
    frozen_ids_.push_back(sim_.particle_id(first + a));
  }
  std::vector<std::uint8_t> bonded(t.size(), 0);
  for (const auto& b : t.bonds)
    if (b.intact) bonded[b.i] = bonded[b.j] = 1;
  double xr = x_right_;
  for (std::size_t i = 0; i < t.size(); ++i) {
    bonded_at_start_.push_back(bonded[i]);
    in_cut_layer_.push_back(q.y[first + i] + q.radius[first + i] > y0_ ? 1 : 0);
    xr = std::max(xr, q.x[first + i] + q.radius[first + i]);
    domain_.added_mass_kg += q.mass[first + i];
  }
  domain_.added_particles += t.size();
  ++tiles_made_;
  ++domain_.recycled_tiles;
  clamped_flag_.resize(q.size(), 0);
  // The ribbon's own bonds to the grains placed before (the previous tile, never moved since
  // it was placed: the geometry is the ribbon's, so their state comes back as it was).
  std::vector<std::uint8_t> now(ribbon_.size(), 0);
  for (std::size_t k : picked) now[k] = 1;
  for (const auto& b : ribbon_.bonds) {
    if (!b.intact || now[b.i] == now[b.j]) continue;
    const std::size_t old = now[b.i] ? b.j : b.i, cur = now[b.i] ? b.i : b.j;
    if (!ribbon_used_[old]) continue;  // beyond the cut: comes with a later tile
    const std::size_t io = index_of_id(ribbon_uid_[old]), ic = index_of_id(ribbon_uid_[cur]);
    if (io == static_cast<std::size_t>(-1) || ic == static_cast<std::size_t>(-1)) continue;
    // The engine orders a pair by index; swapping A and B keeps Fn and Fs and flips the moment.
    const std::size_t si = now[b.i] ? ic : io, sj = now[b.i] ? io : ic;
    BondState st = b.state;
    if (si > sj) st.m_Nm = -st.m_Nm;
    sim_.add_bond(std::min(si, sj), std::max(si, sj), b.sigma_c_Pa, b.tau_c_Pa, st);
    ++domain_.ribbon_bonds;
  }
  ribbon_cut_ += L;
  x_right_ = xr;
  sim_.move_line_wall(right_, x_right_, 0.0);
  set_pressure_geometry();
  return first;
}

void CuttingRun::add_tile() {
  const double L = p_.conveyor.tile_length_m;
  // The next ribbon first (it can fail): nothing is changed until it exists.
  const bool fresh = ribbon_.size() == 0 || ribbon_cut_ + L > ribbon_end_ - r_max_;
  if (fresh) make_ribbon();
  // Release the held tile: it joins the rock the cutter meets.
  const Particles& q = sim_.particles();
  for (std::uint64_t id : frozen_ids_) {
    const std::size_t i = index_of_id(id);
    if (i != static_cast<std::size_t>(-1) && !clamped_flag_[i]) sim_.set_flags(i, static_cast<std::uint8_t>(q.flags[i] & ~kFixed));
  }
  domain_.tile_join_x_m.push_back(x_right_);
  domain_.join_generated.push_back(fresh ? 1 : 0);
  const std::size_t first = place_frozen_tile();
  if (first >= sim_.size()) throw DomainError("steady domain: a tile of the ribbon holds no grains (ribbon too short or too sparse)");
  if (fresh) {
    // A generated join: bonded after the pressure has closed it.
    tile_first_id_ = sim_.particle_id(first);
    tile_pending_ = true;
    bond_wait_ = p_.conveyor.bond_delay_steps;
    ++generated_joins_;
  }
  if (p_.clamp_to_walls) clamp_edges(first);
}

void CuttingRun::manage_domain() {
  try {
    manage_domain_step();
  } catch (const DomainError&) {
    throw;
  } catch (const std::exception& e) {
    // A failure in the middle of a cut (a ribbon the generator refuses, a released grain below
    // the fixed step): the cut stops, and what it computed is kept by the caller.
    throw DomainError(std::string("steady domain: ") + e.what());
  }
}

void CuttingRun::manage_domain_step() {
  const bool conv = p_.conveyor.enabled;
  if (conv && tile_pending_ && --bond_wait_ == 0) {
    // The tile's particles are the ones with ids from tile_first_id_ on: at the end, in order.
    std::size_t first = sim_.size();
    while (first > 0 && sim_.particle_id(first - 1) >= tile_first_id_) --first;
    const double H = y_top_ - y_bottom_;
    const auto target = static_cast<std::size_t>(std::llround(domain_.bulk_bonds_per_m * H));
    domain_.join_bonds += sim_.install_bonds_across(first, p_.conveyor.join_max_gap_ratio, target);
    ++bonded_joins_;
    domain_.join_bonds_per_m = static_cast<double>(domain_.join_bonds) / (H * static_cast<double>(bonded_joins_));
    tile_pending_ = false;
  }
  if (++since_check_ < check_every_) return;
  since_check_ = 0;
  if (conv) {
    const double face = tip_x_ + profile_.front_x_below(p_.depth_of_cut_m);
    if (!tile_pending_ && x_right_ - face < ahead_m_) add_tile();
    const double L = p_.conveyor.tile_length_m;
    if (tip_x_ - behind_m_ >= x_delete_ + L) {
      x_delete_ += L;
      delete_slab(x_delete_);
    }
  }
  if (p_.cuttings.enabled) remove_cuttings();
  domain_.particles_max = std::max(domain_.particles_max, sim_.size());
  // The domain holds up to two tiles more than at the start (one released, one held): the limit
  // is max_growth times that.
  const double W = std::max(x_right_start_ - x_left_, p_.conveyor.tile_length_m);
  const double bound = p_.conveyor.max_growth * static_cast<double>(domain_.particles_start) * (1.0 + 2.0 * p_.conveyor.tile_length_m / W);
  if (conv && static_cast<double>(sim_.size()) > bound) {
    std::ostringstream os;
    os << "steady domain: " << sim_.size() << " grains against " << domain_.particles_start
       << " at the start (limit: conveyor.max_growth = " << p_.conveyor.max_growth
       << " x the start plus two tiles = " << bound << "): the domain cannot keep its grain count bounded";
    throw DomainError(os.str());
  }
}

}  // namespace drillsim::dem
