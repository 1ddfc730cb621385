// ParaView snapshots (HDF5 + XDMF) of DEM runs; see dem_snapshots.hpp.
#include "dem_snapshots.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace drillsim::app {

namespace fs = std::filesystem;

std::vector<std::int32_t> bond_states(const dem::Simulation& sim) {
  std::vector<std::int32_t> st(sim.bond_count(), 0);
  for (const dem::BondBreak& b : sim.breaks())
    if (b.bond < st.size()) st[b.bond] = b.mode == dem::BreakMode::Tension ? 1 : 2;
  return st;
}

SnapshotWriter::SnapshotWriter(std::string h5_path, bool bonds)
    : h5_path_(std::move(h5_path)), bonds_(bonds), file_(h5::open_file(h5_path_, h5::Mode::Create)) {
  h5::attr(file_.get(), "/", "doc", "DEM particle snapshots; open the .xmf files beside this file in ParaView");
}

void SnapshotWriter::add_outline(const std::string& name, std::size_t wall, bool closed) {
  outlines_.push_back({name, wall, closed});
}

void SnapshotWriter::begin_test(const std::string& test, const std::string& xmf_path, const dem::Simulation& sim) {
  test_ = test;
  xmf_ = xmf_path;
  steps_.clear();
  variable_ = false;
  xmf_paths_.push_back(xmf_path);
  const dem::Particles& p = sim.particles();
  n_ = p.size();
  h5::write(file_.get(), "/" + test + "/radius", p.radius, {n_}, "m", "particle radius");
  // Explicit Polyvertex connectivity: ParaView's Xdmf3 reader makes no cells without it.
  std::vector<std::int32_t> ids(n_);
  for (std::size_t i = 0; i < n_; ++i) ids[i] = static_cast<std::int32_t>(i);
  h5::write(file_.get(), "/" + test + "/particle_ids", ids, {n_}, "-", "one vertex cell per particle");
  nb_ = bonds_ ? sim.bond_count() : 0;
  if (nb_ > 0) {
    std::vector<std::int32_t> conn(2 * nb_);
    const auto bonds = sim.bonds();
    for (std::size_t k = 0; k < nb_; ++k) {
      conn[2 * k] = static_cast<std::int32_t>(bonds[k].i);
      conn[2 * k + 1] = static_cast<std::int32_t>(bonds[k].j);
    }
    h5::write(file_.get(), "/" + test + "/bond_connectivity", conn, {nb_, 2}, "-", "particle indices of each bond");
  }
  drawn_ = outlines_;
  for (Outline& o : drawn_) {
    o.vertices = sim.wall_geometry(o.wall).size() / 2;
    std::vector<std::int32_t> conn(o.vertices);
    for (std::size_t k = 0; k < o.vertices; ++k) conn[k] = static_cast<std::int32_t>(k);
    h5::write(file_.get(), "/" + test + "/" + o.name + "_connectivity", conn, {o.vertices}, "-",
              std::string("vertex order of the ") + (o.closed ? "polygon " : "polyline ") + o.name);
  }
}

void SnapshotWriter::write(const dem::Simulation& sim, double porosity, long step) {
  char name[32];
  std::snprintf(name, sizeof name, "step_%09ld", step);
  const std::string g = "/" + test_ + "/" + name;
  const dem::Particles& p = sim.particles();
  const std::size_t n = p.size();
  const std::size_t nb = bonds_ ? sim.bond_count() : 0;
  const hid_t f = file_.get();
  // A domain whose grains come and go (the steady-state cutting domain): the grains' radius,
  // vertex cells and engine ids, and the bond connectivity, are written with every snapshot.
  const bool own = n != n_ || nb != nb_ || variable_;
  if (own) {
    variable_ = true;
    std::vector<std::int32_t> ids(n);
    std::vector<double> uid(n);
    for (std::size_t i = 0; i < n; ++i) {
      ids[i] = static_cast<std::int32_t>(i);
      uid[i] = static_cast<double>(sim.particle_id(i));
    }
    h5::write(f, g + "/radius", p.radius, {n}, "m", "particle radius");
    h5::write(f, g + "/particle_ids", ids, {n}, "-", "one vertex cell per particle");
    h5::write(f, g + "/particle_id", uid, {n}, "-", "persistent engine id of each particle (follows it through removals)");
    if (nb > 0) {
      std::vector<std::int32_t> conn(2 * nb);
      const auto bonds = sim.bonds();
      for (std::size_t k = 0; k < nb; ++k) {
        conn[2 * k] = static_cast<std::int32_t>(bonds[k].i);
        conn[2 * k + 1] = static_cast<std::int32_t>(bonds[k].j);
      }
      h5::write(f, g + "/bond_connectivity", conn, {nb, 2}, "-", "particle indices of each bond");
    }
  }
  std::vector<double> pos(3 * n, 0.0), vel(3 * n, 0.0), tens(9 * n, 0.0), mean(n);
  for (std::size_t i = 0; i < n; ++i) {
    pos[3 * i] = p.x[i], pos[3 * i + 1] = p.y[i];
    vel[3 * i] = p.vx[i], vel[3 * i + 1] = p.vy[i];
  }
  const std::vector<dem::Stress2> s = sim.particle_stress(porosity);
  for (std::size_t i = 0; i < n; ++i) {
    tens[9 * i] = s[i].xx, tens[9 * i + 1] = s[i].xy, tens[9 * i + 3] = s[i].yx, tens[9 * i + 4] = s[i].yy;
    mean[i] = s[i].mean();
  }
  std::vector<std::int32_t> broken(n, 0), fixed(n, 0);
  std::vector<std::int32_t> bst = bond_states(sim);
  const auto bonds = sim.bonds();
  for (std::size_t k = 0; k < bonds.size(); ++k)
    if (!bonds[k].intact) ++broken[bonds[k].i], ++broken[bonds[k].j];
  for (std::size_t i = 0; i < n; ++i) fixed[i] = (p.flags[i] & dem::kFixed) ? 1 : 0;
  bst.resize(nb);
  h5::write(f, g + "/position", pos, {n, 3}, "m", "particle centre (x, y, 0)");
  h5::write(f, g + "/velocity", vel, {n, 3}, "m/s", "particle velocity (vx, vy, 0)");
  h5::write(f, g + "/angular_velocity", p.omega, {n}, "rad/s", "counter-clockwise angular velocity");
  h5::write(f, g + "/broken_bonds", broken, {n}, "-", "broken bonds of the particle");
  h5::write(f, g + "/kinematic", fixed, {n}, "-", "1: held at rest (clamped, or the held tile of the conveyor)");
  h5::write(f, g + "/stress", tens, {n, 9}, "Pa",
            "Love-Weber stress per particle (xx, xy, 0, yx, yy, 0, 0, 0, 0), V = pi R^2 t/(1 - porosity), compression negative");
  h5::write(f, g + "/mean_stress", mean, {n}, "Pa", "(sxx + syy)/2");
  if (nb > 0) h5::write(f, g + "/bond_state", bst, {nb}, "-", "0 intact, 1 broken in tension, 2 broken in shear");
  for (const Outline& o : drawn_) {
    const std::vector<double> xy = sim.wall_geometry(o.wall);
    if (xy.size() != 2 * o.vertices)
      throw std::runtime_error("snapshot: wall '" + o.name + "' changed its vertex count");
    std::vector<double> v(3 * o.vertices, 0.0);
    for (std::size_t k = 0; k < o.vertices; ++k) v[3 * k] = xy[2 * k], v[3 * k + 1] = xy[2 * k + 1];
    h5::write(f, g + "/" + o.name + "_position", v, {o.vertices, 3}, "m", o.name + " vertices (x, y, 0) at this time");
  }
  h5::attr(f, g, "time_s", sim.time());
  H5Fflush(f, H5F_SCOPE_GLOBAL);
  steps_.push_back({g, sim.time(), n, nb, own});
  write_xmf();
}

void SnapshotWriter::write_xmf() const {
  const std::string h5 = fs::path(h5_path_).filename().string();
  auto item = [&](const std::string& dims, const std::string& type, int prec, const std::string& path) {
    return "<DataItem Dimensions=\"" + dims + "\" NumberType=\"" + type + "\" Precision=\"" + std::to_string(prec) +
           "\" Format=\"HDF\">" + h5 + ":" + path + "</DataItem>";
  };
  auto attribute = [&](const std::string& name, const char* kind, const char* center, const std::string& data) {
    return "          <Attribute Name=\"" + name + "\" AttributeType=\"" + kind + "\" Center=\"" + center + "\">\n" +
           "            " + data + "\n          </Attribute>\n";
  };
  std::ostringstream o;
  o.precision(17);
  o << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n"
    << "    <Grid Name=\"" << test_ << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const Step& s : steps_) {
    const std::string N = std::to_string(s.n), NB = std::to_string(s.nb);
    const std::string topo = s.own ? s.group : "/" + test_;  // where radius, cells and bonds are
    const std::string geo = "          <Geometry GeometryType=\"XYZ\">\n            " +
                            item(N + " 3", "Float", 8, s.group + "/position") + "\n          </Geometry>\n";
    o << "      <Grid Name=\"" << s.group.substr(s.group.rfind('/') + 1)
      << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
      << "        <Time Value=\"" << s.time_s << "\"/>\n"
      << "        <Grid Name=\"particles\" GridType=\"Uniform\">\n"
      << "          <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << N << "\" NodesPerElement=\"1\">\n"
      << "            " << item(N, "Int", 4, topo + "/particle_ids") << "\n          </Topology>\n"
      << geo << attribute("radius", "Scalar", "Node", item(N, "Float", 8, topo + "/radius"))
      << attribute("velocity", "Vector", "Node", item(N + " 3", "Float", 8, s.group + "/velocity"))
      << attribute("angular_velocity", "Scalar", "Node", item(N, "Float", 8, s.group + "/angular_velocity"))
      << attribute("broken_bonds", "Scalar", "Node", item(N, "Int", 4, s.group + "/broken_bonds"))
      << attribute("kinematic", "Scalar", "Node", item(N, "Int", 4, s.group + "/kinematic"))
      << attribute("stress", "Tensor", "Node", item(N + " 9", "Float", 8, s.group + "/stress"))
      << attribute("mean_stress", "Scalar", "Node", item(N, "Float", 8, s.group + "/mean_stress"))
      << "        </Grid>\n";
    if (s.nb > 0) {
      o << "        <Grid Name=\"bonds\" GridType=\"Uniform\">\n"
        << "          <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << NB << "\" NodesPerElement=\"2\">\n"
        << "            " << item(NB + " 2", "Int", 4, topo + "/bond_connectivity") << "\n          </Topology>\n"
        << geo << attribute("bond_state", "Scalar", "Cell", item(NB, "Int", 4, s.group + "/bond_state"))
        << "        </Grid>\n";
    }
    for (const Outline& w : drawn_) {
      const std::string NV = std::to_string(w.vertices);
      o << "        <Grid Name=\"" << w.name << "\" GridType=\"Uniform\">\n"
        << "          <Topology TopologyType=\"" << (w.closed ? "Polygon" : "Polyline")
        << "\" NumberOfElements=\"1\" NodesPerElement=\"" << NV << "\">\n"
        << "            " << item(NV, "Int", 4, "/" + test_ + "/" + w.name + "_connectivity") << "\n          </Topology>\n"
        << "          <Geometry GeometryType=\"XYZ\">\n            "
        << item(NV + " 3", "Float", 8, s.group + "/" + w.name + "_position") << "\n          </Geometry>\n"
        << "        </Grid>\n";
    }
    o << "      </Grid>\n";
  }
  o << "    </Grid>\n  </Domain>\n</Xdmf>\n";
  const std::string tmp = xmf_ + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << o.str();
    if (!f) throw std::runtime_error("cannot write " + tmp);
  }
  fs::rename(tmp, xmf_);
}

}  // namespace drillsim::app
