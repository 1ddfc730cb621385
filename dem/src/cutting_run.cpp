// Cutting scene set-up and driver (cutting.hpp).
#include "drillsim/dem/cutting.hpp"

#include "drillsim/dem/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

namespace drillsim::dem {

ContactModel cutting_rock_model() {
  ContactModel m;  // linear part: Table 1 defaults
  m.bond.enabled = true;
  m.rolling.model = RollingParams::Model::Tergeist;
  m.damping.normal_ratio = 0.1;
  m.damping.shear_ratio = 0.1;
  return m;
}

void CuttingParams::validate() const {
  sim.validate();
  cutter.validate("cutter.");
  cutter_law.validate("cutter_law.");
  wall_law.validate("wall_law.");
  require_non_negative("pressure_Pa", pressure_Pa);
  if (pressure_redetect_every < 1) throw ParameterError("pressure_redetect_every", 0.0, ">= 1");
  require_positive("depth_of_cut_m", depth_of_cut_m);
  require_non_negative("start_gap_m", start_gap_m);
  require_positive("cut_length_m", cut_length_m);
  speed.validate("speed.");
  servo.validate("servo.");
  // The described ranges hold for the gains as given; the servo's speed-scaled gains
  // (ServoGains::at_speed) are checked by ServoGains::validate alone.
  check_fields(servo, ServoGains::descriptor(), "servo.");
  if (control == AxialControl::ConstantForce) require_positive("target_force_N_m", target_force_N_m);
  rate.validate("rate.");
  if (rate.kind == CuttingRateModel::Kind::YieldOverlap && !sim.contact.elastoplastic.enabled)
    throw ParameterError("rate.kind (D, yield overlap)", 0.0, "contact.elastoplastic.enabled = true",
                         "strategy D acts on the elastoplastic normal contact (seed Eq. 3-4)");
  if (rate.kind == CuttingRateModel::Kind::BondStrength && !sim.contact.bond.enabled)
    throw ParameterError("rate.kind (C, bond strength)", 0.0, "contact.bond.enabled = true",
                         "strategy C acts on the parallel bonds");
  rate.factors(speed.value(), sim.contact.elastoplastic.yield_overlap_m);  // in range at the set speed
  if (sample_every < 1) throw ParameterError("sample_every", 0.0, ">= 1");
  steady.validate("steady.");
  if (fields.enabled) fields.validate("fields.");
  if (min_chip_particles < 2) throw ParameterError("min_chip_particles", static_cast<double>(min_chip_particles), ">= 2");
  require_positive("settle_speed_m_s", settle_speed_m_s);
  cuttings.validate("cuttings.");
  if (conveyor.enabled) conveyor.validate("conveyor.");
}

namespace {
struct Extent {
  double xmin, xmax, ymin, ymax, rmax, dmean;
};
Extent extent_of(const Specimen& s) {
  Extent e{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
           std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(), 0.0, 0.0};
  for (std::size_t i = 0; i < s.size(); ++i) {
    e.xmin = std::min(e.xmin, s.x[i] - s.radius[i]);
    e.xmax = std::max(e.xmax, s.x[i] + s.radius[i]);
    e.ymin = std::min(e.ymin, s.y[i] - s.radius[i]);
    e.ymax = std::max(e.ymax, s.y[i] + s.radius[i]);
    e.rmax = std::max(e.rmax, s.radius[i]);
    e.dmean += 2.0 * s.radius[i];
  }
  e.dmean /= static_cast<double>(s.size());
  return e;
}

// Mean over columns (width = mean diameter) of the highest particle top, leaving out one
// column at each end (the corners are rounded).
double top_surface(const Particles& p, double xmin, double xmax, double w) {
  const std::size_t nc = std::max<std::size_t>(1, static_cast<std::size_t>((xmax - xmin) / w));
  std::vector<double> top(nc, -std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto c = std::min(nc - 1, static_cast<std::size_t>(std::max(0.0, (p.x[i] - xmin) / w)));
    top[c] = std::max(top[c], p.y[i] + p.radius[i]);
  }
  double s = 0.0;
  std::size_t n = 0;
  for (std::size_t c = (nc > 4 ? 1 : 0); c < (nc > 4 ? nc - 1 : nc); ++c)
    if (std::isfinite(top[c])) {
      s += top[c];
      ++n;
    }
  return s / static_cast<double>(n);
}

PressureBoundaryParams pressure_params(const CuttingParams& p, std::vector<std::size_t> dry, double x_right,
                                       double y_bottom, double rmax) {
  PressureBoundaryParams pb;
  pb.pressure_Pa = p.pressure_Pa;
  pb.redetect_every = p.pressure_redetect_every;
  pb.dry_walls = std::move(dry);
  constexpr double far = 1e3;
  pb.excluded_regions = {Box{x_right - rmax, far, -far, far}, Box{-far, far, -far, y_bottom + rmax}};
  return pb;
}

// Is (x, y) inside the counter-clockwise convex polygon?
bool inside(const CutterProfile& c, double x, double y) {
  for (std::size_t k = 0; k < c.size(); ++k) {
    const std::size_t u = (k + 1) % c.size();
    if ((c.x_m[u] - c.x_m[k]) * (y - c.y_m[k]) - (c.y_m[u] - c.y_m[k]) * (x - c.x_m[k]) < 0.0) return false;
  }
  return true;
}
}  // namespace

CuttingRun::CuttingRun(const Specimen& rock, const CuttingParams& p)
    : p_(p), sim_(p.sim), servo_(p.servo.at_speed(p.speed.value())),
      fields_(p.fields.enabled ? p.fields : FieldGridParams{}) {
  p_.validate();
  if (rock.size() < 16) throw ParameterError("specimen particles", static_cast<double>(rock.size()), ">= 16");
  profile_ = make_cutter_profile(p_.cutter);
  // Conveyor with block and first ribbon in one specimen: the block is its left part.
  Specimen block_part;
  const bool split = p_.conveyor.enabled && p_.conveyor.block_width_m > 0.0;
  if (split) {
    double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin;
    for (std::size_t i = 0; i < rock.size(); ++i) {
      xmin = std::min(xmin, rock.x[i] - rock.radius[i]);
      xmax = std::max(xmax, rock.x[i]);
    }
    const double xs = xmin + p_.conveyor.block_width_m;
    if (!(xs < xmax - p_.conveyor.tile_length_m))
      throw ParameterError("conveyor.block_width_m", p_.conveyor.block_width_m,
                           "< specimen width - tile_length_m", "the specimen must hold the block and at least a tile of ribbon");
    // The block and, held at rest behind it, the ribbon's first tile: the block settles against
    // its own continuation, and the tile is released when the next one is placed.
    const double xt = xs + p_.conveyor.tile_length_m;
    std::vector<std::uint8_t> beyond(rock.size(), 0);
    for (std::size_t i = 0; i < rock.size(); ++i) beyond[i] = rock.x[i] >= xt ? 1 : 0;
    block_part = specimen_subset(rock, beyond);
    block_part.flags.assign(block_part.size(), 0);
    std::size_t b = 0;
    for (std::size_t i = 0; i < rock.size(); ++i)
      if (!beyond[i]) block_part.flags[b++] = rock.x[i] >= xs ? kFixed : 0;
    // The whole specimen is the first ribbon; its block grains are inserted already (their
    // engine ids are their block indices, the block being added first, in order).
    ribbon_ = rock;
    ribbon_used_.assign(rock.size(), 0);
    ribbon_uid_.assign(rock.size(), 0);
    std::uint64_t id = 0;
    for (std::size_t i = 0; i < rock.size(); ++i)
      if (!beyond[i]) {
        ribbon_used_[i] = 1;
        ribbon_uid_[i] = id;
        if (rock.x[i] >= xs) frozen_ids_.push_back(id);
        ++id;
      }
    ribbon_cut_ = xt;
    ribbon_end_ = xmax;
    domain_.ribbons = 1;
  }
  const Specimen& blk = split ? block_part : rock;
  const Extent e = extent_of(blk);
  d_mean_ = e.dmean;
  r_max_ = e.rmax;
  x_right_ = e.xmax;
  y_bottom_ = e.ymin;
  const double d = p_.depth_of_cut_m;
  const double H = e.ymax - e.ymin;
  if (d >= 0.5 * H)
    throw ParameterError("depth_of_cut_m", d, "< half the block height " + std::to_string(0.5 * H) + " m",
                         "the depth of cut is larger than the block allows");
  if (d < 2.0 * d_mean_) {
    std::ostringstream os;
    os << "depth of cut " << d << " m is below two mean particle diameters (" << 2.0 * d_mean_
       << " m): the cut is resolved by fewer than two grains";
    if (!p_.allow_shallow_cut)
      throw ParameterError("depth_of_cut_m", d, ">= 2 mean particle diameters = " + std::to_string(2.0 * d_mean_) + " m",
                           "set allow_shallow_cut to run it anyway with a resolution warning");
    warnings_.push_back("resolution: " + os.str());
  }

  // Settle under the cutting boundaries in a damped copy of the model (the cut starts at rest).
  {
    SimulationParams sp = p_.sim;
    sp.contact.damping.local_alpha = std::max(sp.contact.damping.local_alpha, 0.7);
    sp.contact.damping.normal_ratio = std::max(sp.contact.damping.normal_ratio, 0.5);
    sp.track_energy = false;
    Simulation settle(sp);
    settle.add_specimen(blk);
    const std::size_t r = settle.add_wall(LineWall{x_right_, 0.0, -1.0, 0.0, 0.0, 0.0, p_.wall_law});
    const std::size_t b = settle.add_wall(LineWall{0.0, y_bottom_, 0.0, 1.0, 0.0, 0.0, p_.wall_law});
    if (p_.pressure_Pa > 0.0) settle.set_pressure_boundary(pressure_params(p_, {r, b}, x_right_, y_bottom_, r_max_));
    for (std::size_t k = 0; k < p_.settle_max_steps; k += 200) {
      settle.step(200);
      settle_steps_ += 200;
      if (settle.max_speed() < p_.settle_speed_m_s) break;
    }
    Specimen s = settle.specimen();
    std::fill(s.vx.begin(), s.vx.end(), 0.0);
    std::fill(s.vy.begin(), s.vy.end(), 0.0);
    std::fill(s.omega.begin(), s.omega.end(), 0.0);
    sim_.add_specimen(s);
  }
  right_ = sim_.add_wall(LineWall{x_right_, 0.0, -1.0, 0.0, 0.0, 0.0, p_.wall_law});
  bottom_ = sim_.add_wall(LineWall{0.0, y_bottom_, 0.0, 1.0, 0.0, 0.0, p_.wall_law});
  // The transfer drops the wall contacts' friction history (a Specimen has none): let the
  // walls take their share of the load again in the cutting model itself.
  if (p_.pressure_Pa > 0.0) sim_.set_pressure_boundary(pressure_params(p_, {right_, bottom_}, x_right_, y_bottom_, r_max_));
  for (std::size_t k = 0; k < p_.settle_final_steps; k += 200) {
    sim_.step(200);
    settle_steps_ += 200;
  }
  if (p_.clamp_to_walls) {
    // Grains within a tenth of a mean diameter of the right or bottom wall are held at rest.
    clamp_edges(0);
  } else if (p_.pressure_Pa == 0.0) {
    warnings_.push_back("boundary: at zero pressure only wall friction holds the block; it can split through and "
                        "be thrown about (docs/RESULTS.md): set clamp_to_walls");
  }

  // Surfaces after settling; the cutter in front of the left surface at the depth of cut.
  const Particles& pp = sim_.particles();
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin;
  for (std::size_t i = 0; i < pp.size(); ++i) {
    xmin = std::min(xmin, pp.x[i] - pp.radius[i]);
    xmax = std::max(xmax, pp.x[i] + pp.radius[i]);
  }
  y_top_ = top_surface(pp, xmin, xmax, d_mean_);
  x_left_ = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < pp.size(); ++i)
    if (pp.y[i] + pp.radius[i] >= y_top_ - d - r_max_) x_left_ = std::min(x_left_, pp.x[i] - pp.radius[i]);
  const double gap = p_.start_gap_m > 0.0 ? p_.start_gap_m : 0.5 * d_mean_;
  y0_ = y_top_ - d;
  x0_ = x_left_ - gap - profile_.front_x_below(d);
  // No particle may start inside or touching the cutter (a rough top can reach above y_top).
  for (int it = 0; it < 50; ++it) {
    double worst = 0.0;
    for (std::size_t i = 0; i < pp.size(); ++i) {
      const double lx = pp.x[i] - x0_, ly = pp.y[i] - y0_;
      const double dist = profile_.distance(lx, ly);
      const double pen = inside(profile_, lx, ly) ? pp.radius[i] + dist : pp.radius[i] - dist;
      worst = std::max(worst, pen);
    }
    if (worst <= 0.0) break;
    x0_ -= worst + 0.05 * d_mean_;
  }
  const double face_end = x0_ + p_.cut_length_m + profile_.front_x_below(d);
  const double margin = std::max(2.0 * d, 4.0 * d_mean_);
  if (!p_.conveyor.enabled && face_end > x_right_ - margin)
    throw ParameterError("cut_length_m", p_.cut_length_m,
                         "<= " + std::to_string(p_.cut_length_m - (face_end - (x_right_ - margin))) + " m",
                         "the cutter face must stop " + std::to_string(margin) +
                             " m before the right wall (max(2 DOC, 4 particle diameters)); make the block longer");
  cutter_ = sim_.add_wall(cutter_mesh(profile_, x0_, y0_, p_.cutter_law));
  tip_x_ = x0_;
  tip_y_ = y0_;
  set_pressure_geometry();

  // Kinematics and the rate model at the start speed.
  v_ = p_.speed.value();
  mode_ = p_.control;
  target_ = p_.control == AxialControl::ConstantForce ? p_.target_force_N_m : 0.0;
  base_dp_ = p_.sim.contact.elastoplastic.yield_overlap_m;
  rate_v_ = v_;
  rate_f_ = p_.rate.factors(v_, base_dp_);
  sim_.apply_rate(rate_f_);
  t0_ = sim_.time();
  counters0_ = sim_.counters();
  breaks0_ = breaks_seen_ = sim_.breaks().size();
  bonded_at_start_.assign(sim_.size(), 0);
  for (const auto& bd : sim_.bonds())
    if (bd.intact) bonded_at_start_[bd.i] = bonded_at_start_[bd.j] = 1;
  // The layer the cutter removes: disks reaching above the tip level at the start.
  in_cut_layer_.assign(sim_.size(), 0);
  for (std::size_t i = 0; i < pp.size(); ++i) in_cut_layer_[i] = pp.y[i] + pp.radius[i] > y0_ ? 1 : 0;
  clamped_flag_.resize(sim_.size(), 0);
  setup_domain(margin);
}

void CuttingRun::setup_domain(double margin) {
  domain_.particles_start = domain_.particles_max = sim_.size();
  domain_.mass_start_kg = domain_mass_kg();
  const bool conv = p_.conveyor.enabled;
  if (!conv && !p_.cuttings.enabled) return;
  // Particles come and go: hold Δt fixed (a tile grain is drawn from the same distribution, so
  // the critical step stays within the margin of time_step_factor).
  sim_.set_time_step(sim_.time_step());
  const double d = p_.depth_of_cut_m;
  check_every_ = p_.cuttings.check_every > 0 ? p_.cuttings.check_every : p_.sample_every;
  cut_up_m_ = p_.cuttings.height_above_surface_m > 0 ? p_.cuttings.height_above_surface_m : d;
  cut_behind_m_ = p_.cuttings.distance_behind_m > 0 ? p_.cuttings.distance_behind_m : 2.0 * d_mean_;
  if (!conv) return;
  const ConveyorParams& cv = p_.conveyor;
  const double width = x_right_ - x_left_;
  if (cv.tile_length_m < 4.0 * d_mean_)
    throw ParameterError("conveyor.tile_length_m", cv.tile_length_m, ">= 4 mean grain diameters = " + std::to_string(4.0 * d_mean_) + " m",
                         "a tile must hold several grains across");
  {
    SpecimenParams tp = cv.tile;
    tp.width_m = cv.ribbon_length_m;
    try {
      tp.validate("conveyor.tile.");
    } catch (const ParameterError& e) {
      throw ParameterError("conveyor.ribbon_length_m", cv.ribbon_length_m, "a ribbon the generator accepts", e.what());
    }
  }
  behind_m_ = cv.behind_m > 0 ? cv.behind_m : std::max(3.0 * d, 8.0 * d_mean_);
  const double behind_min = std::max(2.0 * d, 4.0 * d_mean_);
  if (behind_m_ < behind_min)
    throw ParameterError("conveyor.behind_m", behind_m_, ">= max(2 DOC, 4 grain diameters) = " + std::to_string(behind_min) + " m",
                         "the rock under and just behind the cutter must stay");
  ahead_m_ = cv.ahead_m > 0 ? cv.ahead_m : width - behind_m_;
  // The rock ahead of the face includes the held tile: the free rock must keep the margin.
  const double ahead_min = margin + cv.tile_length_m;
  if (ahead_m_ < ahead_min)
    throw ParameterError(cv.ahead_m > 0 ? "conveyor.ahead_m" : "conveyor.behind_m", cv.ahead_m > 0 ? ahead_m_ : behind_m_,
                         cv.ahead_m > 0 ? ">= tile_length_m + max(2 DOC, 4 grain diameters) = " + std::to_string(ahead_min) + " m"
                                        : "<= block width - " + std::to_string(ahead_min) + " m = " + std::to_string(width - ahead_min) + " m",
                         "the rock ahead of the cutter face (ahead_m, default block width - behind_m) must hold a tile and the "
                         "face's margin to the right wall");
  if (ahead_m_ > width)
    throw ParameterError("conveyor.ahead_m", ahead_m_, "<= block width = " + std::to_string(width) + " m");
  if (!(cv.tile.height_m > 0.0) || std::abs(cv.tile.height_m - (y_top_ - y_bottom_)) > 0.25 * (y_top_ - y_bottom_))
    throw ParameterError("conveyor.tile.height_m", cv.tile.height_m,
                         "within 25 % of the block height " + std::to_string(y_top_ - y_bottom_) + " m",
                         "tiles are generated at the block's height (the app sets it from [specimen])");
  x_delete_ = x_left_;
  x_right_start_ = x_right_;
  // Bonds per metre crossing vertical lines through the inner block (the join's target).
  const Particles& q = sim_.particles();
  const std::vector<BondRecord> bonds = sim_.bonds();
  double crossings = 0.0;
  const int lines = 7;
  for (int k = 1; k <= lines; ++k) {
    const double x = x_left_ + width * (0.15 + 0.7 * (k - 1) / (lines - 1));
    for (const auto& b : bonds)
      if (b.intact && (q.x[b.i] < x) != (q.x[b.j] < x)) crossings += 1.0;
  }
  domain_.bulk_bonds_per_m = crossings / lines / (y_top_ - y_bottom_);
}

void CuttingRun::set_pressure_geometry() {
  // The cutting boundary at the walls' present place (the conveyor moves the right wall).
  if (p_.pressure_Pa > 0.0)
    sim_.set_pressure_boundary(pressure_params(p_, {right_, bottom_, cutter_}, x_right_, y_bottom_, r_max_));
}

double CuttingRun::time_s() const { return sim_.time() - t0_; }
double CuttingRun::tip_x_m() const { return sim_.wall_geometry(cutter_)[0]; }
double CuttingRun::tip_y_m() const { return sim_.wall_geometry(cutter_)[1]; }
double CuttingRun::progress() const { return std::clamp(travel_m() / p_.cut_length_m, 0.0, 1.0); }

void CuttingRun::set_speed(double v) {
  require_range("speed_m_s", v, 0.0, 50.0);
  p_.rate.factors(v, base_dp_);  // throws when the rate law leaves its range
  if (v != v_) servo_.retune(p_.servo.at_speed(v));
  v_ = v;
}

void CuttingRun::set_depth(double depth, double ramp_s) {
  require_positive("depth_of_cut_m", depth);
  require_non_negative("ramp_s", ramp_s);
  mode_ = AxialControl::ConstantDepth;
  target_ = 0.0;
  const double h = sim_.time_step();
  ramp_left_ = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(ramp_s / h)));
  ramp_vy_ = -(depth - depth_of_cut_m()) / (static_cast<double>(ramp_left_) * h);
  if (depth == depth_of_cut_m()) ramp_left_ = 0;
}

void CuttingRun::set_force_target(double fn) {
  require_positive("target_force_N_m", fn);
  if (mode_ != AxialControl::ConstantForce) {
    servo_ = PidServo(p_.servo.at_speed(v_));
    mode_ = AxialControl::ConstantForce;
  }
  target_ = fn;
  ramp_left_ = 0;
}

void CuttingRun::step_once() {
  const double h = sim_.time_step();
  double vy = 0.0;
  if (mode_ == AxialControl::ConstantForce) {
    vy = servo_.update(target_, fn_, h);
  } else if (ramp_left_ > 0) {
    vy = ramp_vy_;
    --ramp_left_;
  }
  vy_ = vy;
  sim_.set_wall_motion(cutter_, v_, vy);
  if (v_ != rate_v_) {  // the law is evaluated (and validated) only when the speed changes
    rate_f_ = p_.rate.factors(v_, base_dp_);
    rate_v_ = v_;
  }
  sim_.apply_rate(rate_f_);  // seed §3.4: the macroscopic cutting speed drives the model
  sim_.step();
  // The engine moves the pivot (= tip) by v·h; the same arithmetic keeps tip_ identical to it.
  tip_x_ += v_ * h;
  tip_y_ += vy * h;
  const WallLoad l = sim_.wall_load(cutter_);
  ft_ = -l.fx_N;
  fn_ = l.fy_N;
  if (check_every_ > 0) manage_domain();
  const auto& br = sim_.breaks();
  for (; breaks_seen_ < br.size(); ++breaks_seen_) (br[breaks_seen_].mode == BreakMode::Tension ? n_tension_ : n_shear_)++;
  if (l.contacts > 0 && first_contact_travel_ < 0.0) first_contact_travel_ = travel_m();
  if (rec_ft_) {
    rec_ft_->push_back(ft_);
    rec_fn_->push_back(fn_);
  }
  s_ft_ += ft_;
  s_fn_ += fn_;
  s_depth_ += depth_of_cut_m();
  s_v_ += v_;
  s_vy_ += vy;
  s_contacts_ = std::max<std::uint32_t>(s_contacts_, static_cast<std::uint32_t>(l.contacts));
  if (++in_sample_ == p_.sample_every) push_sample();
  if (p_.fields.enabled && first_contact_travel_ >= 0.0) {
    const double skip = p_.steady.skip_distance_m > 0.0 ? p_.steady.skip_distance_m : p_.steady.skip_depths * p_.depth_of_cut_m;
    if (travel_m() >= first_contact_travel_ + skip && ++field_count_ % p_.fields.sample_every == 0)
      fields_.accumulate(sim_, tip_x_, tip_y_);
  }
}

void CuttingRun::push_sample() {
  const double m = static_cast<double>(in_sample_);
  auto& s = series_;
  s.time_s.push_back(time_s());
  s.travel_m.push_back(travel_m());
  s.tip_x_m.push_back(tip_x_);
  s.tip_y_m.push_back(tip_y_);
  s.depth_m.push_back(s_depth_ / m);
  s.speed_m_s.push_back(s_v_ / m);
  s.vy_m_s.push_back(s_vy_ / m);
  s.ft_N_m.push_back(s_ft_ / m);
  s.fn_N_m.push_back(s_fn_ / m);
  s.target_N_m.push_back(target_);
  s.contacts.push_back(s_contacts_);
  s.broken_tension.push_back(n_tension_);
  s.broken_shear.push_back(n_shear_);
  s.particles.push_back(static_cast<std::uint32_t>(sim_.size()));
  in_sample_ = 0;
  s_ft_ = s_fn_ = s_depth_ = s_v_ = s_vy_ = 0.0;
  s_contacts_ = 0;
}

void CuttingRun::step(std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) step_once();
}

std::size_t CuttingRun::advance_time(double dt) {
  require_non_negative("advance_time dt_s", dt);
  const auto n = static_cast<std::size_t>(std::llround(dt / sim_.time_step()));
  step(n);
  return n;
}

std::size_t CuttingRun::advance_distance(double dx) {
  require_non_negative("advance_distance dx_m", dx);
  if (!(v_ > 0.0) && dx > 0.0) throw ParameterError("speed_m_s", v_, "> 0", "advance_distance needs the cutter to move");
  const double goal = travel_m() + dx;
  std::size_t n = 0;
  while (travel_m() < goal) {
    step_once();
    ++n;
  }
  return n;
}

void CuttingRun::run(const std::function<bool(const CuttingRun&)>& on_chunk, std::size_t chunk) {
  if (chunk < 1) chunk = 1;
  if (!(v_ > 0.0)) throw ParameterError("speed_m_s", v_, "> 0", "run() needs the cutter to move");
  while (!finished()) {
    for (std::size_t k = 0; k < chunk && !finished(); ++k) step_once();
    if (on_chunk && !on_chunk(*this)) return;
  }
}

IntervalResult CuttingRun::advance_interval(const IntervalCommand& c) {
  require_positive("interval.duration_s", c.duration_s);
  set_speed(c.speed_m_s);
  IntervalResult r;
  r.depth_start_m = depth_of_cut_m();
  r.travel_start_m = travel_m();
  const double h = sim_.time_step();
  const auto n = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(c.duration_s / h)));
  if (c.control == AxialControl::ConstantDepth) set_depth(c.depth_of_cut_m, static_cast<double>(n) * h);
  else set_force_target(c.target_force_N_m);
  std::vector<double> ft, fn;
  ft.reserve(n);
  fn.reserve(n);
  rec_ft_ = &ft;
  rec_fn_ = &fn;
  double sd = 0.0;
  try {
    for (std::size_t k = 0; k < n; ++k) {
      step_once();
      sd += depth_of_cut_m();
    }
  } catch (...) {
    rec_ft_ = rec_fn_ = nullptr;
    throw;
  }
  rec_ft_ = rec_fn_ = nullptr;
  r.steps = n;
  r.duration_s = static_cast<double>(n) * h;
  r.ft_N_m = estimate_mean(ft);
  r.fn_N_m = estimate_mean(fn);
  r.mean_depth_m = sd / static_cast<double>(n);
  r.depth_end_m = depth_of_cut_m();
  r.travel_end_m = travel_m();
  return r;
}

std::uint64_t CuttingRun::broken_tension() const { return n_tension_; }
std::uint64_t CuttingRun::broken_shear() const { return n_shear_; }

Counters CuttingRun::counters() const {
  Counters c = sim_.counters();
  c.steps -= counters0_.steps;
  c.particle_steps -= counters0_.particle_steps;
  c.contact_updates -= counters0_.contact_updates;
  c.rebuilds -= counters0_.rebuilds;
  c.chain_detections -= counters0_.chain_detections;
  return c;
}

ChipStats CuttingRun::chips() const {
  return find_chips(sim_, p_.min_chip_particles, bonded_at_start_, in_cut_layer_);
}

std::vector<std::uint32_t> CuttingRun::cutter_contact_particles() const {
  const Particles& pp = sim_.particles();
  const double tx = tip_x_m(), ty = tip_y_m();
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < pp.size(); ++i)
    if (profile_.distance(pp.x[i] - tx, pp.y[i] - ty) < pp.radius[i]) out.push_back(static_cast<std::uint32_t>(i));
  return out;
}

CuttingSummary CuttingRun::summary(const SteadyWindowParams& wp) const {
  CuttingSummary s;
  const auto& S = series_;
  s.window = detect_steady_window(S.travel_m, S.ft_N_m, S.fn_N_m, S.depth_m, S.contacts, wp);
  s.broken_tension = n_tension_;
  s.broken_shear = n_shear_;
  s.travel_m = travel_m();
  s.time_s = time_s();
  s.cost = counters();
  s.chips = chips();
  s.warnings = warnings_;
  const auto& w = s.window;
  if (w.end > w.begin) {
    const std::size_t b = w.begin, m = w.end - w.begin;
    auto sub = [&](const std::vector<double>& v) { return std::span<const double>(v).subspan(b, m); };
    s.ft_N_m = estimate_mean(sub(S.ft_N_m));
    s.fn_N_m = estimate_mean(sub(S.fn_N_m));
    s.ft_fn_error_corr =
        mean_error_correlation(sub(S.ft_N_m), sub(S.fn_N_m), std::max(s.ft_N_m.batch_size, s.fn_N_m.batch_size));
    s.aggressiveness = estimate_ratio(sub(S.ft_N_m), sub(S.fn_N_m));
    s.specific_energy_Pa = specific_energy(sub(S.ft_N_m), sub(S.depth_m));
    s.drilling_strength_Pa = drilling_strength(sub(S.fn_N_m), sub(S.depth_m));
    s.depth_m = estimate_mean(sub(S.depth_m));
    double v = 0.0;
    for (double x : sub(S.speed_m_s)) v += x;
    s.speed_m_s = v / static_cast<double>(m);
    const std::uint64_t t0 = b > 0 ? S.broken_tension[b - 1] : 0, s0 = b > 0 ? S.broken_shear[b - 1] : 0;
    s.broken_tension_window = S.broken_tension[w.end - 1] - t0;
    s.broken_shear_window = S.broken_shear[w.end - 1] - s0;
    s.stationarity = assess_stationarity(sub(S.travel_m), sub(S.ft_N_m), sub(S.fn_N_m));
    if (p_.conveyor.enabled && !domain_.tile_join_x_m.empty()) {
      std::vector<double> face(m), jr, jg;
      const double front = profile_.front_x_below(p_.depth_of_cut_m);
      for (std::size_t k = 0; k < m; ++k) face[k] = S.tip_x_m[b + k] + front;
      for (std::size_t k = 0; k < domain_.tile_join_x_m.size(); ++k)
        (domain_.join_generated[k] ? jg : jr).push_back(domain_.tile_join_x_m[k]);
      const double hw = 0.25 * p_.conveyor.tile_length_m;
      s.joins_ribbon = join_crossing(face, sub(S.ft_N_m), sub(S.fn_N_m), jr, jg, hw);
      s.joins_generated = join_crossing(face, sub(S.ft_N_m), sub(S.fn_N_m), jg, jr, hw);
    }
  }
  s.domain = domain_;
  s.domain.particles_end = sim_.size();
  s.domain.mass_end_kg = domain_mass_kg();
  if (w.end > w.begin && s.depth_m.mean < 2.0 * d_mean_) {
    std::ostringstream os;
    os << "resolution: the mean depth of cut in the window, " << s.depth_m.mean << " m, is below two mean particle diameters ("
       << 2.0 * d_mean_ << " m)";
    s.warnings.push_back(os.str());
  }
  if (s.stationarity.evaluated && !s.stationarity.stationary) s.warnings.push_back("stationarity: " + s.stationarity.note);
  if (!w.usable) s.warnings.push_back("steady window: " + (w.note.empty() ? std::string("not usable") : w.note));
  else if (!w.settled) s.warnings.push_back("steady window: " + w.note);
  return s;
}

}  // namespace drillsim::dem
