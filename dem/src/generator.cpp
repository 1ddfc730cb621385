#include "drillsim/dem/generator.hpp"

#include "drillsim/dem/simulation.hpp"

#include <cmath>
#include <algorithm>
#include <numbers>
#include <sstream>

namespace drillsim::dem {

const params::Descriptor<SpecimenParams>& SpecimenParams::descriptor() {
  using P = SpecimenParams;
  using K = Distribution::Kind;
  static const params::Descriptor<P> d{
      "specimen.",
      {params::real<&P::radius_m, &Distribution::mean>(
           "radius_m", "m", 300e-6, 0, 0.1,
           "mean particle radius R (Table 1: 300 um); if not given, dem.fidelity scales it (draft: x2)", true)
           .named("radius_m.mean"),
       params::real<&P::radius_m, &Distribution::spread>(
           "radius_spread_m", "m", 75e-6, 0, 0.1,
           "half-width (uniform) or standard deviation (normal) of R (Table 1: 75 um); scaled like radius_m")
           .named("radius_m.spread"),
       params::enumeration<&P::radius_m, &Distribution::kind>(
           "radius_distribution", "uniform",
           std::vector<std::pair<std::string, K>>{{"uniform", K::Uniform}, {"normal", K::Normal}, {"constant", K::Constant}},
           "distribution of R (normal: cut at +-3 sd)")
           .named("radius_m.kind"),
       params::real<&P::density_kg_m3>("density_kg_m3", "kg/m3", 2630.0, 0, 3e4, "grain density rho (Table 1)", true),
       // The standard fidelity's specimen: 25 x 50 mean diameters of Table 1 grains.
       params::real<&P::width_m>("width_m", "m", 0.015, 0, 10.0,
                                 "specimen width (if not given: dem.fidelity; draft 12 mm, standard 15 mm, fine 30 mm)", true),
       params::real<&P::height_m>("height_m", "m", 0.030, 0, 10.0,
                                  "specimen height (if not given: dem.fidelity; draft 24 mm, standard 30 mm, fine 60 mm)", true),
       // The engine takes any 64-bit seed (conveyor tiles hash theirs); the range is the case's.
       params::integer<&P::seed>("seed", 1, 0, 2147483647, "random seed of the packing, the bond strengths and alpha_f")
           .unchecked(),
       params::real<&P::target_porosity>("target_porosity", "-", 0.0, 0, 0.95,
                                         "0: the jammed packing's porosity; else a target in [0.10, 0.30] within porosity_tolerance"),
       params::real<&P::porosity_tolerance>("porosity_tolerance", "-", 0.02, 0, 1, "allowed |porosity - target_porosity|", true),
       params::real<&P::install_stress_Pa>("install_stress_Pa", "Pa", 1e6, 0, 1e9,
                                           "isotropic packing stress at which bonds are installed", true),
       params::real<&P::confining_pressure_Pa>("confining_pressure_Pa", "Pa", 0.0, 0, 1e9,
                                               "pressure on the outer chain while the bonded specimen relaxes")},
      [](P& p) {
        Distribution& r = p.radius_m;
        if (r.kind == K::Constant || r.spread == 0.0) r = Distribution::constant(r.mean);
      }};
  return d;
}

void SpecimenParams::validate(const std::string& pre) const {
  check_fields(*this, descriptor(), pre);
  radius_m.validate_positive(pre + "radius_m");
  if (target_porosity != 0.0 && !(target_porosity >= 0.10 && target_porosity <= 0.30))
    throw ParameterError(pre + "target_porosity", target_porosity, "0 (jammed) or [0.10, 0.30]",
                         "a random packing of disks cannot be made denser than ~0.10 (hexagonal order gives "
                         "0.093) and is not jammed above ~0.2");
  if (threads < 1 || threads > 256) throw ParameterError(pre + "threads", threads, "[1, 256]");
  if (growth_steps < 100) throw ParameterError(pre + "growth_steps", static_cast<double>(growth_steps), ">= 100");
  require_positive(pre + "relax_speed_m_s", relax_speed_m_s);
  const double rmax = radius_m.max_value();
  if (width_m < 8 * rmax || height_m < 8 * rmax)
    throw ParameterError(pre + (width_m < height_m ? "width_m" : "height_m"), std::min(width_m, height_m),
                         ">= 8 × the largest radius = " + std::to_string(8 * rmax) + " m");
}

namespace {
void settle(Simulation& sim, const SpecimenParams& p, std::size_t& steps) {
  for (std::size_t k = 0; k < p.max_relax_steps; k += 200) {
    sim.step(200);
    steps += 200;
    if (sim.max_speed() < p.relax_speed_m_s) break;
  }
}

double wall_stress(const Simulation& sim, double W, double H) {
  double f = 0.0;
  for (std::size_t w = 0; w < 4; ++w) {
    const WallLoad l = sim.wall_load(w);
    f += std::hypot(l.fx_N, l.fy_N);
  }
  return f / (2.0 * (W + H) * kDepth_m);
}
}  // namespace

GeneratedSpecimen generate_specimen(const SpecimenParams& p, const ContactModel& model) {
  p.validate();
  model.validate();
  GeneratedSpecimen out;
  const double W = p.width_m, H = p.height_m;
  Rng rng(hash_pair(p.seed, 0x5EC1ULL, 0));
  std::vector<double> radii;
  double area = 0.0;
  const double target = (1.0 - (p.target_porosity > 0 ? p.target_porosity : 0.16)) * W * H;
  while (area < target) {
    const double r = p.radius_m.sample(rng);
    radii.push_back(r);
    area += std::numbers::pi * r * r;
  }

  // Random sequential placement without overlap at half size (area fraction ≈ 0.21, far below
  // the ≈0.55 blocking limit), using a grid of cells of the largest diameter.
  const double rmax = 0.5 * p.radius_m.max_value();
  const double cell = 2.0 * rmax;
  const std::size_t gx = static_cast<std::size_t>(W / cell) + 1, gy = static_cast<std::size_t>(H / cell) + 1;
  std::vector<std::vector<std::size_t>> grid(gx * gy);
  std::vector<double> px, py;
  for (std::size_t i = 0; i < radii.size(); ++i) {
    const double r = 0.5 * radii[i];
    bool placed = false;
    for (int attempt = 0; attempt < 10000 && !placed; ++attempt) {
      const double x = r + (W - 2 * r) * rng.uniform(), y = r + (H - 2 * r) * rng.uniform();
      const std::size_t cx = std::min(gx - 1, static_cast<std::size_t>(x / cell));
      const std::size_t cy = std::min(gy - 1, static_cast<std::size_t>(y / cell));
      bool free = true;
      for (std::size_t yy = cy ? cy - 1 : 0; free && yy <= std::min(gy - 1, cy + 1); ++yy)
        for (std::size_t xx = cx ? cx - 1 : 0; free && xx <= std::min(gx - 1, cx + 1); ++xx)
          for (std::size_t j : grid[yy * gx + xx])
            if (std::hypot(px[j] - x, py[j] - y) < r + 0.5 * radii[j]) {
              free = false;
              break;
            }
      if (!free) continue;
      grid[cy * gx + cx].push_back(i);
      px.push_back(x);
      py.push_back(y);
      placed = true;
    }
    if (!placed) throw ParameterError("specimen.target_porosity", p.target_porosity, "a placeable packing",
                                      "random placement failed");
  }

  // Packing: frictionless, damped, inside four walls.
  SimulationParams sp;
  sp.contact.linear = model.linear;
  sp.contact.linear.friction = 0.0;
  sp.contact.damping.local_alpha = 0.7;
  sp.contact.damping.normal_ratio = 0.5;  // local damping alone leaves rattlers bouncing
  sp.threads = p.threads;
  sp.seed = p.seed;
  sp.track_energy = false;
  Simulation pack(sp);
  for (std::size_t i = 0; i < radii.size(); ++i) pack.add_particle(px[i], py[i], 0.5 * radii[i], p.density_kg_m3, 0, p.group);
  WallLaw wl;
  wl.modulus_Pa = model.linear.modulus_Pa;
  wl.friction = 0.0;
  pack.add_wall(LineWall{0, 0, 0, 1, 0, 0, wl});
  pack.add_wall(LineWall{0, H, 0, -1, 0, 0, wl});
  pack.add_wall(LineWall{0, 0, 1, 0, 0, 0, wl});
  pack.add_wall(LineWall{W, 0, -1, 0, 0, 0, wl});
  std::size_t steps = 0;
  for (std::size_t s = 1; s <= p.growth_steps; ++s) {
    const double f = 0.5 + 0.5 * static_cast<double>(s) / static_cast<double>(p.growth_steps);
    for (std::size_t i = 0; i < radii.size(); ++i) pack.set_radius(i, f * radii[i]);
    pack.step();
    ++steps;
  }
  settle(pack, p, steps);
  // Stress installation: scale all radii together until the mean wall stress is σ₀
  // (ΔR/R ≈ ½(σ₀ − σ)/E_c, a stable fixed-point iteration for disk packings).
  double scale = 1.0, sigma = wall_stress(pack, W, H);
  for (int it = 0; it < 400; ++it) {
    if (std::abs(sigma - p.install_stress_Pa) <= 0.2 * p.install_stress_Pa) {
      settle(pack, p, steps);  // accept only a settled stress (growth leaves transients)
      sigma = wall_stress(pack, W, H);
      if (std::abs(sigma - p.install_stress_Pa) <= 0.5 * p.install_stress_Pa) break;
    }
    // A loose packing (no wall stress yet) grows by 0.1 % per 300 steps until it jams.
    const double ds = sigma < 0.1 * p.install_stress_Pa
                          ? 1e-3
                          : std::clamp(0.5 * (p.install_stress_Pa - sigma) / model.linear.modulus_Pa, -2e-3, 2e-3);
    scale *= 1.0 + ds;
    for (std::size_t i = 0; i < radii.size(); ++i) pack.set_radius(i, scale * radii[i]);
    pack.step(300);
    steps += 300;
    sigma = wall_stress(pack, W, H);
  }
  out.wall_stress_Pa = wall_stress(pack, W, H);
  double solid = 0.0;
  for (double r : pack.particles().radius) solid += std::numbers::pi * r * r;
  out.porosity = 1.0 - solid / (W * H);
  out.coordination = pack.coordination_number();
  double sum = 0.0, rsum = 0.0;
  std::size_t nt = 0;
  for (const auto& c : pack.contacts())
    if (c.touching) {
      sum += c.overlap_m;
      ++nt;
    }
  for (double r : pack.particles().radius) rsum += r;
  out.mean_overlap_ratio = nt ? sum / static_cast<double>(nt) / (rsum / static_cast<double>(radii.size())) : 0.0;
  if (out.wall_stress_Pa < 0.1 * p.install_stress_Pa)
    throw ParameterError("specimen.install_stress_Pa", p.install_stress_Pa, "a stress the packing reaches",
                         "the packing did not jam (wall stress " + std::to_string(out.wall_stress_Pa) + " Pa)");
  if (p.target_porosity > 0.0 && std::abs(out.porosity - p.target_porosity) > p.porosity_tolerance) {
    std::ostringstream os;
    os << "not reachable for this radius distribution: the packing jams at porosity " << out.porosity
       << " under the installation stress " << p.install_stress_Pa << " Pa";
    throw ParameterError("specimen.target_porosity", p.target_porosity,
                         "within porosity_tolerance of the jammed porosity", os.str());
  }

  // Bonded relaxation under the confining pressure, walls removed.
  SimulationParams rp;
  rp.contact = model;
  rp.contact.damping.local_alpha = std::max(model.damping.local_alpha, 0.7);
  rp.contact.damping.normal_ratio = std::max(model.damping.normal_ratio, 0.5);
  rp.threads = p.threads;
  rp.seed = p.seed;
  rp.track_energy = false;
  Simulation relax(rp);
  Specimen s = pack.specimen();
  s.contacts.clear();  // frictionless packing history is not the model's
  std::fill(s.vx.begin(), s.vx.end(), 0.0);
  std::fill(s.vy.begin(), s.vy.end(), 0.0);
  std::fill(s.omega.begin(), s.omega.end(), 0.0);
  relax.add_specimen(s);
  if (model.bond.enabled) out.bonds = relax.install_bonds();
  PressureBoundaryParams pb;
  pb.pressure_Pa = p.confining_pressure_Pa;
  pb.group = p.group;
  if (p.confining_pressure_Pa > 0.0) relax.set_pressure_boundary(pb);
  settle(relax, p, steps);
  out.steps = steps;
  out.specimen = relax.specimen();
  std::fill(out.specimen.vx.begin(), out.specimen.vx.end(), 0.0);
  std::fill(out.specimen.vy.begin(), out.specimen.vy.end(), 0.0);
  std::fill(out.specimen.omega.begin(), out.specimen.omega.end(), 0.0);
  return out;
}

}  // namespace drillsim::dem
