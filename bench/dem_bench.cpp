// DEM engine benchmark (docs/PERFORMANCE.md, DEM section):
//  - particle-steps and contact updates per second against specimen size, with 1 and 2
//    threads, unbonded (linear + Coulomb + dashpots, the LAMMPS-comparable model) and bonded
//    (the Table 1 cutting rock: parallel bonds, Tergeist rolling, dashpots);
//  - memory per particle (heap growth when the packing is loaded and the lists built);
//  - the same unbonded packing, stiffness, friction, damping and Δt in LAMMPS
//    (pair_style gran/hooke/history, 2D, set density/disc, fix nve/sphere disc), and the ratio.
// Packings come from the specimen generator (seeded), so both codes see the same disks.
//  - the bonded rock with its rolling springs at a single rate (the step they set alone) against
//    the default rolling sub-steps, and with each feature switched off against all on
//    (--models features): what each costs, and that a feature a scene does not use costs nothing;
//  - two independent simulations at once on two threads against one (--models ensemble).
// Usage: dem_bench [--sizes 1000,5000,20000,50000] [--steps-per-size S] [--threads 1,2]
//                  [--lammps PATH|none] [--lammps-np 1,2]
//                  [--models unbonded,bonded,single_rate,features,ensemble] [--workdir DIR]
// S is the particle-step budget per measurement (steps = S / N, best of 3 runs); default 2e7.
// The last lines are one per size: "ratio N=<n> bonded/lammps=<x> unbonded/lammps=<y>"
// (per particle-step, 1 thread against 1 rank; "lammps=missing" when LAMMPS is not there).
#include "drillsim/dem/cutting.hpp"
#include "drillsim/dem/generator.hpp"
#include "drillsim/dem/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <malloc.h>
#include <numbers>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

using namespace drillsim;
namespace fs = std::filesystem;

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Heap bytes in use (glibc): the growth while a Simulation holds the packing is its memory.
double heap_bytes() {
  const struct mallinfo2 mi = mallinfo2();
  return static_cast<double>(mi.uordblks + mi.hblkhd);
}

std::vector<long> parse_list(const char* s) {
  std::vector<long> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::stol(item));
  return v;
}

// Unbonded comparison model: the cutting rock's linear contact (E = 62 GPa, κ = 2.5, μ = 0.7)
// with ζₙ = ζₛ = 0.1 dashpots and nothing else; energy bookkeeping off (LAMMPS has none).
dem::SimulationParams unbonded_params() {
  dem::SimulationParams s;
  s.contact = dem::cutting_rock_model();
  s.contact.bond.enabled = false;
  s.contact.rolling.model = dem::RollingParams::Model::None;
  s.contact.elastoplastic.enabled = false;
  s.track_energy = false;
  return s;
}

dem::SimulationParams bonded_params() {
  dem::SimulationParams s;
  s.contact = dem::cutting_rock_model();
  s.track_energy = false;
  return s;
}

struct Result {
  double wall_s = 0, particle_steps_per_s = 0, contact_updates_per_s = 0, bytes_per_particle = 0;
  double dt = 0;
  std::size_t steps = 0, contacts_per_particle = 0, sub = 1;
  double coord = 0;
};

Result run_ours(const dem::Specimen& spec, dem::SimulationParams prm, int threads, double budget, double dt,
                bool pressure = false) {
  prm.threads = threads;
  if (dt > 0.0) prm.time_step_s = dt;
  const double rss0 = heap_bytes();
  dem::Simulation sim(prm);
  sim.add_specimen(spec);
  if (pressure) {  // 3000 psi on the whole free surface, chains found every 100 steps
    dem::PressureBoundaryParams pb;
    pb.pressure_Pa = 20.68e6;
    pb.redetect_every = 100;
    sim.set_pressure_boundary(pb);
  }
  sim.step(1);  // builds the lists and the first forces
  Result r;
  r.bytes_per_particle = (heap_bytes() - rss0) / static_cast<double>(spec.size());
  r.dt = sim.time_step();
  r.sub = static_cast<std::size_t>(sim.rolling_substeps());
  r.steps = std::max<std::size_t>(20, static_cast<std::size_t>(budget / static_cast<double>(spec.size())));
  // Best of three equal runs (the machine is shared; the fastest is the least disturbed).
  auto c0 = sim.counters(), c1 = c0;
  r.wall_s = 1e300;
  for (int rep = 0; rep < 3; ++rep) {
    const auto a = sim.counters();
    const double t0 = now_s();
    sim.step(r.steps);
    const double w = now_s() - t0;
    if (w < r.wall_s) {
      r.wall_s = w;
      c0 = a;
      c1 = sim.counters();
    }
  }
  r.particle_steps_per_s = static_cast<double>(c1.particle_steps - c0.particle_steps) / r.wall_s;
  r.contact_updates_per_s = static_cast<double>(c1.contact_updates - c0.contact_updates) / r.wall_s;
  r.coord = static_cast<double>(c1.contact_updates - c0.contact_updates) /
            static_cast<double>(c1.particle_steps - c0.particle_steps);
  return r;
}

// Throughput of k independent simulations of the same packing stepped at once on k threads
// (one std::thread each, one engine thread per simulation: the ensemble path of dem_cut_series
// and force_map), in particle-steps per second summed over the simulations.
double run_ensemble(const dem::Specimen& spec, const dem::SimulationParams& prm, int k, double budget) {
  std::vector<dem::Simulation> sims;
  for (int q = 0; q < k; ++q) {
    dem::SimulationParams p = prm;
    p.threads = 1;
    sims.emplace_back(p);
    sims.back().add_specimen(spec);
    sims.back().step(1);
  }
  const std::size_t steps = std::max<std::size_t>(20, static_cast<std::size_t>(budget / static_cast<double>(spec.size())));
  double best = 1e300;
  for (int rep = 0; rep < 3; ++rep) {
    const double t0 = now_s();
    std::vector<std::thread> pool;
    for (auto& s : sims) pool.emplace_back([&s, steps] { s.step(steps); });
    for (auto& t : pool) t.join();
    best = std::min(best, now_s() - t0);
  }
  return static_cast<double>(k) * static_cast<double>(steps) * static_cast<double>(spec.size()) / best;
}

// LAMMPS input for the same packing and contact law. LAMMPS's gran/hooke Kn is one constant;
// drillsim's kₙ = E·t·2 min(R)/(R_A+R_B) varies per pair (0.6–1 × E·t for Table 1 radii), so
// LAMMPS gets the equal-radius value E·t: the cost per contact does not depend on it.
void write_lammps(const fs::path& dir, const dem::Specimen& spec, const dem::SimulationParams& prm, double dt,
                  std::size_t steps) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300, rmax = 0, rmean = 0;
  for (std::size_t i = 0; i < spec.size(); ++i) {
    x0 = std::min(x0, spec.x[i] - spec.radius[i]);
    x1 = std::max(x1, spec.x[i] + spec.radius[i]);
    y0 = std::min(y0, spec.y[i] - spec.radius[i]);
    y1 = std::max(y1, spec.y[i] + spec.radius[i]);
    rmax = std::max(rmax, spec.radius[i]);
    rmean += spec.radius[i];
  }
  rmean /= static_cast<double>(spec.size());
  const double pad = 20 * rmax;
  {
    std::ofstream d(dir / "packing.data");
    d.precision(17);
    d << "drillsim dem_bench packing\n\n" << spec.size() << " atoms\n1 atom types\n\n";
    d << x0 - pad << " " << x1 + pad << " xlo xhi\n" << y0 - pad << " " << y1 + pad << " ylo yhi\n";
    d << "-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n";
    for (std::size_t i = 0; i < spec.size(); ++i)
      d << i + 1 << " 1 " << 2 * spec.radius[i] << " " << spec.density[i] << " " << spec.x[i] << " " << spec.y[i]
        << " 0\n";
  }
  const auto& L = prm.contact.linear;
  const double kn = L.modulus_Pa * 1.0;  // equal radii, 1 m depth
  const double kt = kn / L.stiffness_ratio;
  const double rho = spec.density.empty() ? 2630.0 : spec.density[0];
  const double meff = 0.5 * rho * std::numbers::pi * rmean * rmean;
  // drillsim's dashpot c = 2ζ√(m_eff k); LAMMPS's is m_eff·γ, so γ = 2ζ√(k/m_eff) at the mean radius.
  const double gn = 2 * prm.contact.damping.normal_ratio * std::sqrt(kn / meff);
  const double gt = 2 * prm.contact.damping.shear_ratio * std::sqrt(kt / meff);
  std::ofstream in(dir / "in.bench");
  in.precision(10);
  in << "units si\ndimension 2\nboundary f f p\natom_style sphere\natom_modify map array\n"
     << "comm_modify vel yes\nread_data packing.data\n"
     << "set group all density/disc " << rho << "\n"
     << "pair_style gran/hooke/history " << kn << " " << kt << " " << gn << " " << gt << " " << L.friction << " 1\n"
     << "pair_coeff * *\n"
     << "neighbor " << prm.skin_ratio * rmax << " bin\nneigh_modify delay 0 every 1 check yes\n"
     << "fix 1 all nve/sphere disc\nfix 2 all enforce2d\n"
     << "timestep " << dt << "\nthermo " << steps << "\nrun " << steps << "\n";
}

// Loop time [s] from LAMMPS's screen output, or < 0.
double lammps_loop_time(const fs::path& out) {
  std::ifstream f(out);
  std::string line;
  while (std::getline(f, line)) {
    const auto k = line.find("Loop time of ");
    if (k != std::string::npos) return std::atof(line.c_str() + k + 13);
  }
  return -1.0;
}

// Best of three LAMMPS runs of DIR/in.bench on np MPI ranks (one thread each): the loop time
// [s], or < 0 when a run failed (reported with the path of its output).
double lammps_best_loop(const fs::path& dir, const std::string& lammps, long np) {
  const std::string out = "lammps_np" + std::to_string(np) + ".out";
  std::ostringstream c;
  c << "cd '" << dir.string() << "' && ";
  if (np > 1) c << "mpirun --allow-run-as-root --oversubscribe -np " << np << " ";
  c << "env OMP_NUM_THREADS=1 '" << lammps << "' -in in.bench -log none > " << out << " 2>&1";
  const std::string cmd = c.str();
  double best = -1.0;
  for (int rep = 0; rep < 3; ++rep) {
    const int rc = std::system(cmd.c_str());
    const double loop = lammps_loop_time(dir / out);
    if (rc != 0 || loop <= 0) {
      std::printf("# LAMMPS np=%ld failed (see %s)\n", np, (dir / out).c_str());
      return -1.0;
    }
    best = best < 0 ? loop : std::min(best, loop);
  }
  return best;
}

// The bonded rock with every engine feature on (elastoplastic normal contact, energy account and
// a pressure boundary added to the cutting rock), and that set with one feature removed.
struct Variant {
  const char* name;
  dem::SimulationParams prm;
  bool pressure;
};

std::vector<Variant> feature_variants() {
  dem::SimulationParams all = bonded_params();
  all.contact.elastoplastic.enabled = true;
  all.track_energy = true;
  std::vector<Variant> v{{"all_on", all, true}};
  dem::SimulationParams x = all;
  x.track_energy = false;
  v.push_back({"-energy", x, true});
  v.push_back({"-pressure", all, false});
  x = all;
  x.contact.elastoplastic.enabled = false;
  v.push_back({"-elastopl", x, true});
  x = all;
  x.contact.rolling.model = dem::RollingParams::Model::None;
  v.push_back({"-rolling", x, true});
  x = all;
  x.contact.damping.normal_ratio = x.contact.damping.shear_ratio = 0.0;
  v.push_back({"-dashpots", x, true});
  x = all;
  x.contact.bond.enabled = false;
  v.push_back({"-bonds", x, true});
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<long> sizes{1000, 5000, 20000, 50000}, threads{1, 2}, lnp{1, 2};
  bool run_unbonded = true, run_bonded = true, run_single = true, run_features = false, run_ensemble_rows = false;
  double budget = 2e7;
  std::string lammps = "/usr/bin/lmp";
  fs::path work = fs::temp_directory_path() / "drillsim_dem_bench";
  for (int a = 1; a < argc; ++a) {
    auto next = [&]() -> const char* {
      if (a + 1 >= argc) {
        std::fprintf(stderr, "dem_bench: %s needs a value\n", argv[a]);
        std::exit(2);
      }
      return argv[++a];
    };
    if (!std::strcmp(argv[a], "--sizes")) sizes = parse_list(next());
    else if (!std::strcmp(argv[a], "--threads")) threads = parse_list(next());
    else if (!std::strcmp(argv[a], "--steps-per-size")) budget = std::atof(next());
    else if (!std::strcmp(argv[a], "--lammps")) lammps = next();
    else if (!std::strcmp(argv[a], "--lammps-np")) lnp = parse_list(next());
    else if (!std::strcmp(argv[a], "--workdir")) work = next();
    else if (!std::strcmp(argv[a], "--models")) {
      std::stringstream ss(next());
      std::string item;
      run_unbonded = run_bonded = run_single = run_features = run_ensemble_rows = false;
      while (std::getline(ss, item, ',')) {
        if (item == "unbonded") run_unbonded = true;
        else if (item == "bonded") run_bonded = true;
        else if (item == "single_rate") run_single = true;
        else if (item == "features") run_features = true;
        else if (item == "ensemble") run_ensemble_rows = true;
        else {
          std::fprintf(stderr, "dem_bench: unknown model %s (unbonded, bonded, single_rate, features, ensemble)\n",
                       item.c_str());
          return 2;
        }
      }
    }
    else {
      std::fprintf(stderr, "dem_bench: unknown argument %s\n", argv[a]);
      return 2;
    }
  }
  const bool want_lammps = lammps != "none";
  const bool with_lammps = want_lammps && fs::exists(lammps);
  if (want_lammps && !with_lammps)
    std::printf("# LAMMPS not found at %s: its rows and ratios are missing (install the Debian package lammps)\n",
                lammps.c_str());
  fs::create_directories(work);
  std::printf("%8s %-12s %4s %9s %7s %9s %12s %12s %8s %9s %4s %12s\n", "N", "model", "thr", "steps", "wall_s",
              "nbr/part", "part-step/s", "contact/s", "B/part", "dt_ns", "sub", "part-us/s");
  struct Ratio {
    std::size_t n = 0;
    double bonded = 0, unbonded = 0, lammps = 0;
  };
  std::vector<Ratio> ratios;
  for (long n : sizes) {
    // Square specimen with N disks: area per disk π R̄²(1 + s²/(3R̄²)) / (1 − 0.16).
    const double rbar = 300e-6, spread = 75e-6;
    const double a_disk = std::numbers::pi * (rbar * rbar + spread * spread / 3.0) / 0.84;
    dem::SpecimenParams sp;
    sp.width_m = sp.height_m = std::sqrt(a_disk * static_cast<double>(n));
    sp.seed = 7;
    sp.growth_steps = 1000;
    sp.max_relax_steps = 2000;
    sp.threads = 1;
    const double tg = now_s();
    dem::GeneratedSpecimen g = dem::generate_specimen(sp, dem::cutting_rock_model());
    const double gen_s = now_s() - tg;
    dem::Specimen bonded = g.specimen, loose = g.specimen;
    loose.bonds.clear();
    loose.contacts.clear();
    std::printf("# N=%zu generated in %.1f s (porosity %.3f, %zu bonds)\n", g.specimen.size(), gen_s, g.porosity,
                g.bonds);
    Ratio ratio;
    ratio.n = g.specimen.size();
    auto row = [&](const char* name, long t, const Result& r, std::size_t sub) {
      std::printf("%8zu %-12s %4ld %9zu %7.2f %9.2f %12.4g %12.4g %8.0f %9.3f %4zu %12.4g\n", g.specimen.size(), name, t,
                  r.steps, r.wall_s, r.coord, r.particle_steps_per_s, r.contact_updates_per_s, r.bytes_per_particle,
                  r.dt * 1e9, sub, r.particle_steps_per_s * r.dt * 1e6);
      std::fflush(stdout);
    };
    double dt_loose = 0;
    if (run_unbonded)
      for (long t : threads) {
        const Result r = run_ours(loose, unbonded_params(), static_cast<int>(t), budget, 0.0);
        dt_loose = r.dt;
        if (t == 1) ratio.unbonded = r.particle_steps_per_s;
        row("unbonded", t, r, r.sub);
      }
    if (run_bonded)
      for (long t : threads) {
        const Result r = run_ours(bonded, bonded_params(), static_cast<int>(t), budget, 0.0);
        if (t == 1) ratio.bonded = r.particle_steps_per_s;
        row("bonded", t, r, r.sub);
      }
    if (run_single) {
      dem::SimulationParams s1 = bonded_params();
      s1.rolling_substeps = 1;
      const Result r = run_ours(bonded, s1, 1, budget, 0.0);
      row("bonded_1rate", 1, r, r.sub);
    }
    if (run_features)
      for (const Variant& v : feature_variants()) {
        const dem::Specimen& spec = v.prm.contact.bond.enabled ? bonded : loose;
        const Result r = run_ours(spec, v.prm, 1, budget, 0.0, v.pressure);
        row(v.name, 1, r, r.sub);
      }
    if (run_ensemble_rows) {
      // One bonded simulation alone against two at once (two cores): the ensemble speed-up.
      const double one = run_ensemble(bonded, bonded_params(), 1, budget);
      const double two = run_ensemble(bonded, bonded_params(), 2, budget);
      std::printf("# N=%zu ensemble: 1 simulation %.4g, 2 simulations at once %.4g particle-steps/s: %.2fx\n",
                  g.specimen.size(), one, two, two / one);
      std::fflush(stdout);
    }
    if (with_lammps && dt_loose <= 0.0) {  // LAMMPS runs at the unbonded model's step
      dem::Simulation probe(unbonded_params());
      probe.add_specimen(loose);
      dt_loose = probe.time_step();
    }
    if (with_lammps && dt_loose > 0.0) {
      const std::size_t steps = std::max<std::size_t>(20, static_cast<std::size_t>(budget / static_cast<double>(n)));
      const fs::path dir = work / fs::path("n").concat(std::to_string(n));
      fs::create_directories(dir);
      write_lammps(dir, loose, unbonded_params(), dt_loose, steps);
      for (long np : lnp) {
        const double loop = lammps_best_loop(dir, lammps, np);
        if (loop < 0) continue;
        const double rate = static_cast<double>(g.specimen.size()) * static_cast<double>(steps) / loop;
        if (np == 1) ratio.lammps = rate;
        std::printf("%8zu %-12s %4ld %9zu %7.2f %9s %12.4g %12s %8s %9.3f %4s %12.4g\n", g.specimen.size(), "LAMMPS", np,
                    steps, loop, "-", rate, "-", "-", dt_loose * 1e9, "-", rate * dt_loose * 1e6);
        std::fflush(stdout);
      }
    }
    ratios.push_back(ratio);
  }
  // The prescribed summary: per particle-step, drillsim 1 thread against LAMMPS 1 rank (unbonded,
  // same packing and Δt as drillsim's unbonded row).
  for (const Ratio& r : ratios) {
    std::printf("ratio N=%zu", r.n);
    if (r.lammps > 0.0) {
      if (r.bonded > 0.0) std::printf(" bonded/lammps=%.3g", r.bonded / r.lammps);
      if (r.unbonded > 0.0) std::printf(" unbonded/lammps=%.3g", r.unbonded / r.lammps);
    } else {
      std::printf(with_lammps ? " lammps=failed" : " lammps=missing");
    }
    std::printf("\n");
  }
  return 0;
}
