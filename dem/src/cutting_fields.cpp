// Cutter-frame field averages (cutting_fields.hpp).
#include "drillsim/dem/cutting_fields.hpp"

#include "drillsim/dem/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

namespace drillsim::dem {

const params::Descriptor<FieldGridParams>& FieldGridParams::descriptor() {
  using P = FieldGridParams;
  const P d0;
  static const params::Descriptor<P> d{
      "fields.",
      {params::boolean<&P::enabled>("fields", d0.enabled, "accumulate cutter-frame field grids (seed Fig. 8, 13)")
           .named("enabled"),
       params::real<&P::x_min_m>("field_x_min_m", "m", d0.x_min_m, -1, 1, "field grid, cutter frame: x min").named("x_min_m"),
       params::real<&P::x_max_m>("field_x_max_m", "m", d0.x_max_m, -1, 1, "field grid: x max").named("x_max_m"),
       params::real<&P::y_min_m>("field_y_min_m", "m", d0.y_min_m, -1, 1, "field grid: y min").named("y_min_m"),
       params::real<&P::y_max_m>("field_y_max_m", "m", d0.y_max_m, -1, 1, "field grid: y max").named("y_max_m"),
       params::integer<&P::nx>("field_nx", static_cast<long>(d0.nx), 1, 2000, "field grid cells along x").named("nx"),
       params::integer<&P::ny>("field_ny", static_cast<long>(d0.ny), 1, 2000, "field grid cells along y").named("ny"),
       params::integer<&P::sample_every>("field_sample_every_steps", static_cast<long>(d0.sample_every), 1, 100000000,
                                         "DEM steps between field samples")
           .named("sample_every")}};
  return d;
}

void FieldGridParams::validate(const std::string& pre) const {
  check_fields(*this, descriptor(), pre);
  require_finite(pre + "x_min_m", x_min_m);
  require_finite(pre + "y_min_m", y_min_m);
  if (!(x_max_m > x_min_m)) throw ParameterError(pre + "x_max_m", x_max_m, "> x_min_m = " + std::to_string(x_min_m));
  if (!(y_max_m > y_min_m)) throw ParameterError(pre + "y_max_m", y_max_m, "> y_min_m = " + std::to_string(y_min_m));
  if (nx < 1 || nx > 2000) throw ParameterError(pre + "nx", static_cast<double>(nx), "[1, 2000]");
  if (ny < 1 || ny > 2000) throw ParameterError(pre + "ny", static_cast<double>(ny), "[1, 2000]");
  if (sample_every < 1) throw ParameterError(pre + "sample_every", 0.0, ">= 1");
}

CutterFrameFields::CutterFrameFields(const FieldGridParams& p) : g_(p) {
  g_.validate();
  clear();
}

void CutterFrameFields::clear() {
  samples_ = 0;
  for (auto* v : {&fn_, &vr_, &npair_, &sxx_, &syy_, &sxy_, &npart_}) v->assign(cells(), 0.0);
}

std::size_t CutterFrameFields::cell_of(double x, double y) const {
  const double fx = (x - g_.x_min_m) / g_.dx(), fy = (y - g_.y_min_m) / g_.dy();
  if (!(fx >= 0.0 && fy >= 0.0)) return cells();
  const auto ix = static_cast<std::size_t>(fx), iy = static_cast<std::size_t>(fy);
  if (ix >= g_.nx || iy >= g_.ny) return cells();
  return iy * g_.nx + ix;
}

void CutterFrameFields::accumulate(const Simulation& sim, double tx, double ty) {
  const Particles& p = sim.particles();
  const std::size_t nc = cells();
  // Pairs: neighbour-list contacts (sorted by (i, j)) merged with the intact bonds.
  const auto cs = sim.contacts();
  const auto bs = sim.bonds();
  struct B {
    std::uint64_t key;
    double fn;
  };
  std::vector<B> bonds;
  bonds.reserve(bs.size());
  for (const auto& b : bs)
    if (b.intact) bonds.push_back({(std::uint64_t(b.i) << 32) | b.j, b.state.fn_N});
  std::sort(bonds.begin(), bonds.end(), [](const B& a, const B& b) { return a.key < b.key; });
  auto pair_sample = [&](std::uint32_t i, std::uint32_t j, double fn) {
    const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i];
    const double d = std::hypot(dx, dy);
    if (!(d > 0.0)) return;
    const double nx = dx / d, ny = dy / d;
    const double delta = p.radius[i] + p.radius[j] - d;
    const double aA = p.radius[i] - 0.5 * delta, aB = p.radius[j] - 0.5 * delta;
    const double cx = p.x[i] + aA * nx, cy = p.y[i] + aA * ny;
    const std::size_t c = cell_of(cx - tx, cy - ty);
    if (c >= nc) return;
    // Contact-point velocities: v + ω × r with r = +aA n (on A) and −aB n (on B).
    const double vax = p.vx[i] - p.omega[i] * aA * ny, vay = p.vy[i] + p.omega[i] * aA * nx;
    const double vbx = p.vx[j] + p.omega[j] * aB * ny, vby = p.vy[j] - p.omega[j] * aB * nx;
    fn_[c] += fn;
    vr_[c] += std::hypot(vbx - vax, vby - vay);
    npair_[c] += 1.0;
  };
  std::size_t q = 0;
  for (const auto& r : cs) {
    const std::uint64_t key = (std::uint64_t(r.i) << 32) | r.j;
    while (q < bonds.size() && bonds[q].key < key) {  // bond-only pair (not in the list)
      pair_sample(static_cast<std::uint32_t>(bonds[q].key >> 32), static_cast<std::uint32_t>(bonds[q].key & 0xffffffffu), bonds[q].fn);
      ++q;
    }
    const bool bonded = q < bonds.size() && bonds[q].key == key;
    if (!r.touching && !bonded) continue;
    pair_sample(r.i, r.j, (r.touching ? r.fn_N : 0.0) + (bonded ? bonds[q].fn : 0.0));
    if (bonded) ++q;
  }
  for (; q < bonds.size(); ++q)
    pair_sample(static_cast<std::uint32_t>(bonds[q].key >> 32), static_cast<std::uint32_t>(bonds[q].key & 0xffffffffu), bonds[q].fn);
  // Love–Weber: particle_stress × particle volume = Σ f⊗l per particle.
  const auto st = sim.particle_stress(0.0);
  const double va = g_.dx() * g_.dy() * kDepth_m;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t c = cell_of(p.x[i] - tx, p.y[i] - ty);
    if (c >= nc) continue;
    const double v = std::numbers::pi * p.radius[i] * p.radius[i] * kDepth_m / va;
    sxx_[c] += st[i].xx * v;
    syy_[c] += st[i].yy * v;
    sxy_[c] += 0.5 * (st[i].xy + st[i].yx) * v;
    npart_[c] += 1.0;
  }
  ++samples_;
}

namespace {
std::vector<double> per_pair(const std::vector<double>& s, const std::vector<double>& n) {
  std::vector<double> out(s.size());
  for (std::size_t k = 0; k < s.size(); ++k) out[k] = n[k] > 0.0 ? s[k] / n[k] : std::numeric_limits<double>::quiet_NaN();
  return out;
}
std::vector<double> per_sample(const std::vector<double>& s, std::size_t m) {
  std::vector<double> out(s.size(), 0.0);
  if (m == 0) return out;
  for (std::size_t k = 0; k < s.size(); ++k) out[k] = s[k] / static_cast<double>(m);
  return out;
}
}  // namespace

std::vector<double> CutterFrameFields::normal_force_N() const { return per_pair(fn_, npair_); }
std::vector<double> CutterFrameFields::relative_velocity_m_s() const { return per_pair(vr_, npair_); }
std::vector<double> CutterFrameFields::stress_xx_Pa() const { return per_sample(sxx_, samples_); }
std::vector<double> CutterFrameFields::stress_yy_Pa() const { return per_sample(syy_, samples_); }
std::vector<double> CutterFrameFields::stress_xy_Pa() const { return per_sample(sxy_, samples_); }
std::vector<double> CutterFrameFields::volumetric_stress_Pa() const {
  std::vector<double> out = per_sample(sxx_, samples_);
  const auto yy = per_sample(syy_, samples_);
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = 0.5 * (out[k] + yy[k]);
  return out;
}
std::vector<double> CutterFrameFields::pairs_per_sample() const { return per_sample(npair_, samples_); }
std::vector<double> CutterFrameFields::particles_per_sample() const { return per_sample(npart_, samples_); }

}  // namespace drillsim::dem
