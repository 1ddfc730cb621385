// Specimen files and cache of the DEM scenes; see dem_specimen.hpp.
#include "dem_specimen.hpp"

#include "drillsim/h5/h5.hpp"
#include "drillsim/app/run.hpp"
#include "drillsim/util/text.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace drillsim::app {

namespace fs = std::filesystem;

namespace {
constexpr const char* kFormat = "drillsim-dem-specimen-1";

/// Every bit of a double: the parameters text decides whether a file matches a case.
std::string num(double v) { return util::num_exact(v); }

std::string dist(const dem::Distribution& d) {
  const char* k = d.kind == dem::Distribution::Kind::Constant  ? "constant"
                  : d.kind == dem::Distribution::Kind::Uniform ? "uniform"
                                                               : "normal";
  return std::string(k) + " " + num(d.mean) + " " + num(d.spread) + " " + num(d.cut_sd);
}

template <class T>
std::vector<T> field(const std::vector<T>& v, std::size_t n, T fill) {
  return v.size() == n ? v : std::vector<T>(n, fill);
}
}  // namespace

std::string specimen_parameters_text(const dem::SpecimenParams& p, const dem::ContactModel& m) {
  std::ostringstream o;
  // A change of dem::generate_specimen that changes its output must change this line.
  o << "format = " << kFormat << "\n"
    << "width_m = " << num(p.width_m) << "\nheight_m = " << num(p.height_m) << "\nradius_m = " << dist(p.radius_m)
    << "\ndensity_kg_m3 = " << num(p.density_kg_m3) << "\ntarget_porosity = " << num(p.target_porosity)
    << "\nporosity_tolerance = " << num(p.porosity_tolerance) << "\ninstall_stress_Pa = " << num(p.install_stress_Pa)
    << "\nseed = " << p.seed << "\nconfining_pressure_Pa = " << num(p.confining_pressure_Pa)
    << "\ngrowth_steps = " << p.growth_steps << "\nmax_relax_steps = " << p.max_relax_steps
    << "\nrelax_speed_m_s = " << num(p.relax_speed_m_s) << "\ngroup = " << p.group;
  o << "\ncontact = " << num(m.linear.modulus_Pa) << " " << num(m.linear.stiffness_ratio) << " " << num(m.linear.friction)
    << "\nelastoplastic = " << m.elastoplastic.enabled << " " << num(m.elastoplastic.yield_overlap_m) << " "
    << num(m.elastoplastic.hardening_ratio) << "\nrolling = " << static_cast<int>(m.rolling.model) << " "
    << num(m.rolling.plastic_moment_N_m) << " " << dist(m.rolling.free_rolling_angle_rad) << " "
    << num(m.rolling.rolling_friction) << "\ndamping = " << num(m.damping.normal_ratio) << " "
    << num(m.damping.shear_ratio) << " " << num(m.damping.local_alpha) << " " << m.damping.no_tension
    << "\nbond = " << m.bond.enabled << " " << num(m.bond.modulus_Pa) << " " << num(m.bond.stiffness_ratio) << " "
    << num(m.bond.radius_multiplier) << " " << dist(m.bond.tensile_strength_Pa) << " "
    << dist(m.bond.shear_strength_Pa) << " " << num(m.bond.install_gap_ratio) << "\n";
  return o.str();
}

std::string fnv1a_hex(const std::string& text) { return util::hex64(util::fnv1a64(text)); }

void save_specimen(const std::string& path, const dem::Specimen& s, const SpecimenInfo& info) {
  const fs::path target(path);
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  // Per process: MPI ranks sharing a cache may save the same specimen at once; each renames a
  // complete file of its own into place.
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  {
    h5::Staged f(path, tmp, "specimen file");
    const hid_t id = f.get();
    const std::size_t n = s.size();
    const std::vector<hsize_t> dn{n};
    const std::string P = "/specimen/particles/";
    h5::write(id, P + "x", s.x, dn, "m", "centre x");
    h5::write(id, P + "y", s.y, dn, "m", "centre y");
    h5::write(id, P + "radius", s.radius, dn, "m", "radius");
    h5::write(id, P + "theta", field(s.theta, n, 0.0), dn, "rad", "rotation");
    h5::write(id, P + "density", s.density, dn, "kg/m3", "density");
    h5::write(id, P + "vx", field(s.vx, n, 0.0), dn, "m/s", "velocity x");
    h5::write(id, P + "vy", field(s.vy, n, 0.0), dn, "m/s", "velocity y");
    h5::write(id, P + "omega", field(s.omega, n, 0.0), dn, "rad/s", "angular velocity");
    h5::write(id, P + "flags", field(s.flags, n, std::uint8_t{0}), dn, "-", "dem::ParticleFlag bits");
    std::vector<std::int32_t> grp(n, 0);
    for (std::size_t k = 0; k < s.group.size() && k < n; ++k) grp[k] = s.group[k];
    h5::write(id, P + "group", grp, dn, "-", "particle group");

    const std::size_t nb = s.bonds.size();
    std::vector<std::uint32_t> bi(nb), bj(nb);
    std::vector<double> sc(nb), tc(nb), fn(nb), fsb(nb), mb(nb);
    std::vector<std::uint8_t> intact(nb);
    for (std::size_t k = 0; k < nb; ++k) {
      const auto& b = s.bonds[k];
      bi[k] = b.i, bj[k] = b.j, sc[k] = b.sigma_c_Pa, tc[k] = b.tau_c_Pa;
      fn[k] = b.state.fn_N, fsb[k] = b.state.fs_N, mb[k] = b.state.m_Nm, intact[k] = b.intact ? 1 : 0;
    }
    const std::string B = "/specimen/bonds/";
    const std::vector<hsize_t> db{nb};
    h5::write(id, B + "i", bi, db, "-", "first particle");
    h5::write(id, B + "j", bj, db, "-", "second particle");
    h5::write(id, B + "sigma_c_Pa", sc, db, "Pa", "tensile strength drawn for the bond");
    h5::write(id, B + "tau_c_Pa", tc, db, "Pa", "shear strength drawn for the bond");
    h5::write(id, B + "fn_N", fn, db, "N", "bond normal force (compression positive)");
    h5::write(id, B + "fs_N", fsb, db, "N", "bond shear force");
    h5::write(id, B + "m_Nm", mb, db, "N m", "bond moment");
    h5::write(id, B + "intact", intact, db, "-", "1 intact, 0 broken");

    const std::size_t nc = s.contacts.size();
    std::vector<std::uint32_t> ci(nc), cj(nc);
    std::vector<double> cf(nc), cd(nc), cm(nc);
    for (std::size_t k = 0; k < nc; ++k) {
      const auto& h = s.contacts[k];
      ci[k] = h.i, cj[k] = h.j, cf[k] = h.fs_N, cd[k] = h.delta_max_m, cm[k] = h.moment_N_m;
    }
    const std::string C = "/specimen/contacts/";
    const std::vector<hsize_t> dc{nc};
    h5::write(id, C + "i", ci, dc, "-", "first particle");
    h5::write(id, C + "j", cj, dc, "-", "second particle");
    h5::write(id, C + "fs_N", cf, dc, "N", "tangential spring force (history)");
    h5::write(id, C + "delta_max_m", cd, dc, "m", "largest overlap (elastoplastic history)");
    h5::write(id, C + "moment_N_m", cm, dc, "N m", "rolling moment (history)");

    const std::string G = "/specimen";
    h5::attr(id, G, "format", kFormat);
    h5::attr(id, G, "drillsim_version", info.code_version);
    h5::attr(id, G, "parameters", info.parameters);
    h5::attr(id, G, "hash", info.hash);
    h5::attr(id, G, "porosity", info.porosity);
    h5::attr(id, G, "coordination", info.coordination);
    h5::attr(id, G, "mean_overlap_ratio", info.mean_overlap_ratio);
    h5::attr(id, G, "wall_stress_Pa", info.wall_stress_Pa);
    h5::attr(id, G, "bonds_installed", info.bonds_installed);
    h5::attr(id, G, "generation_steps", info.generation_steps);
    h5::attr(id, G, "generation_wall_s", info.generation_wall_s);
    f.commit();
  }
}

dem::Specimen load_specimen(const std::string& path, SpecimenInfo* info) {
  if (!fs::exists(path)) throw std::runtime_error("specimen file " + path + " does not exist");
  h5::Handle f = h5::open_file(path, h5::Mode::Read);
  const hid_t id = f.get();
  if (!h5::exists(id, "/specimen/particles/x") || h5::attr_string(id, "/specimen", "format") != kFormat)
    throw std::runtime_error(path + " is not a drillsim specimen file (format " + kFormat + ")");
  dem::Specimen s;
  const std::string P = "/specimen/particles/";
  s.x = h5::read_f64(id, P + "x");
  s.y = h5::read_f64(id, P + "y");
  s.radius = h5::read_f64(id, P + "radius");
  s.theta = h5::read_f64(id, P + "theta");
  s.density = h5::read_f64(id, P + "density");
  s.vx = h5::read_f64(id, P + "vx");
  s.vy = h5::read_f64(id, P + "vy");
  s.omega = h5::read_f64(id, P + "omega");
  s.flags = h5::read_u8(id, P + "flags");
  const auto grp = h5::read_i32(id, P + "group");
  s.group.assign(grp.begin(), grp.end());
  const std::size_t n = s.x.size();
  for (const auto* v : {&s.y, &s.radius, &s.theta, &s.density, &s.vx, &s.vy, &s.omega})
    if (v->size() != n) throw std::runtime_error(path + ": particle arrays of different lengths");
  if (s.flags.size() != n || s.group.size() != n) throw std::runtime_error(path + ": particle arrays of different lengths");

  const std::string B = "/specimen/bonds/";
  const auto bi = h5::read_u32(id, B + "i"), bj = h5::read_u32(id, B + "j");
  const auto sc = h5::read_f64(id, B + "sigma_c_Pa"), tc = h5::read_f64(id, B + "tau_c_Pa");
  const auto fn = h5::read_f64(id, B + "fn_N"), fsb = h5::read_f64(id, B + "fs_N"), mb = h5::read_f64(id, B + "m_Nm");
  const auto intact = h5::read_u8(id, B + "intact");
  const std::size_t nb = bi.size();
  if (bj.size() != nb || sc.size() != nb || tc.size() != nb || fn.size() != nb || fsb.size() != nb ||
      mb.size() != nb || intact.size() != nb)
    throw std::runtime_error(path + ": bond arrays of different lengths");
  s.bonds.resize(nb);
  for (std::size_t k = 0; k < nb; ++k) {
    if (bi[k] >= n || bj[k] >= n) throw std::runtime_error(path + ": bond " + std::to_string(k) + " names no particle");
    s.bonds[k] = {bi[k], bj[k], sc[k], tc[k], {fn[k], fsb[k], mb[k]}, intact[k] != 0};
  }
  const std::string C = "/specimen/contacts/";
  const auto ci = h5::read_u32(id, C + "i"), cj = h5::read_u32(id, C + "j");
  const auto cf = h5::read_f64(id, C + "fs_N"), cd = h5::read_f64(id, C + "delta_max_m"),
             cm = h5::read_f64(id, C + "moment_N_m");
  const std::size_t nc = ci.size();
  if (cj.size() != nc || cf.size() != nc || cd.size() != nc || cm.size() != nc)
    throw std::runtime_error(path + ": contact arrays of different lengths");
  s.contacts.resize(nc);
  for (std::size_t k = 0; k < nc; ++k) s.contacts[k] = {ci[k], cj[k], cf[k], cd[k], cm[k]};

  if (info) {
    const std::string G = "/specimen";
    info->parameters = h5::attr_string(id, G, "parameters");
    info->hash = h5::attr_string(id, G, "hash");
    info->code_version = h5::attr_string(id, G, "drillsim_version");
    info->porosity = h5::attr_double(id, G, "porosity");
    info->coordination = h5::attr_double(id, G, "coordination");
    info->mean_overlap_ratio = h5::attr_double(id, G, "mean_overlap_ratio");
    info->wall_stress_Pa = h5::attr_double(id, G, "wall_stress_Pa");
    info->bonds_installed = h5::attr_double(id, G, "bonds_installed");
    info->generation_steps = h5::attr_double(id, G, "generation_steps");
    info->generation_wall_s = h5::attr_double(id, G, "generation_wall_s");
  }
  return s;
}

void check_specimen_source(const Case& c, const DemSetup& s) {
  const CaseTable& sp = c.table("specimen");
  std::error_code ec;
  auto under_file = [](const fs::path& p) { return !first_non_directory(fs::absolute(p).parent_path().string()).empty(); };
  if (!s.specimen_file.empty()) {
    const std::string& path = s.specimen_file;
    if (fs::is_directory(path, ec)) sp.fail("file", "a specimen HDF5 file, not a directory");
    if (fs::exists(path, ec)) {
      try {
        (void)load_specimen(path);
      } catch (const std::exception& e) {
        throw InputError(c.file() + ": field 'specimen.file' = \"" + path + "\": cannot load it: " + e.what());
      }
      c.add_input(path);
    } else if (under_file(path)) {
      sp.fail("file", "a path whose directory is not a file", "the generated specimen could not be saved there");
    }
    return;
  }
  if (fs::exists(s.cache_dir, ec) && !fs::is_directory(s.cache_dir, ec))
    throw InputError(c.file() + ": the specimen cache '" + s.cache_dir +
                     "' (specimen.cache_dir or $DRILLSIM_SPECIMEN_CACHE) is a file, not a directory");
  if (under_file(fs::path(s.cache_dir) / "x"))
    throw InputError(c.file() + ": the specimen cache '" + s.cache_dir + "' lies under a file");
}

ObtainedSpecimen obtain_specimen(const Case& c, const DemSetup& s) {
  ObtainedSpecimen o;
  const std::string text = specimen_parameters_text(s.specimen, s.model);
  const std::string hash = fnv1a_hex(text);
  auto load = [&](const std::string& path, const char* source) {
    try {
      o.specimen = load_specimen(path, &o.info);
    } catch (const std::exception& e) {
      throw InputError(c.file() + ": field 'specimen.file' = \"" + path + "\": cannot load it: " + e.what());
    }
    o.source = source;
    o.path = path;
    o.matches_case = o.info.parameters == text;
  };
  std::string path;
  if (!s.specimen_file.empty()) {
    path = s.specimen_file;
    if (fs::exists(path)) {
      load(path, "file");
      return o;
    }
  } else {
    path = (fs::path(s.cache_dir) / ("specimen_" + hash + ".h5")).string();
    if (s.reuse && fs::exists(path)) {
      load(path, "cache");
      if (o.matches_case) return o;  // else a hash collision or a stale file: generate anew
      o = ObtainedSpecimen{};
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  dem::GeneratedSpecimen g;
  try {
    g = dem::generate_specimen(s.specimen, s.model);
  } catch (const dem::ParameterError& e) {
    throw_input_error(c, e);
  }
  o.specimen = std::move(g.specimen);
  o.info.parameters = text;
  o.info.hash = hash;
  o.info.code_version = version_string();
  o.info.porosity = g.porosity;
  o.info.coordination = g.coordination;
  o.info.mean_overlap_ratio = g.mean_overlap_ratio;
  o.info.wall_stress_Pa = g.wall_stress_Pa;
  o.info.bonds_installed = static_cast<double>(g.bonds);
  o.info.generation_steps = static_cast<double>(g.steps);
  o.info.generation_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  o.source = "generated";
  o.path = path;
  save_specimen(path, o.specimen, o.info);
  return o;
}

}  // namespace drillsim::app
