#include "drillsim/drillstring/string_model.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace drillsim::ds {

double Section::polar_moment_m4() const {
  return M_PI * (std::pow(od_m, 4) - std::pow(id_m, 4)) / 32.0;
}
double Section::area_m2() const { return M_PI * (od_m * od_m - id_m * id_m) / 4.0; }
double Section::torsional_yield_torque_N_m() const {
  return yield_strength_Pa / std::sqrt(3.0) * polar_moment_m4() / (0.5 * od_m);
}
double TopDrive::omega_rad_s() const { return rpm * 2.0 * M_PI / 60.0; }

namespace {
[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument(what); }
}  // namespace

void validate(const StringParams& p) {
  if (p.sections.empty()) bad("string: at least one section is needed");
  for (std::size_t i = 0; i < p.sections.size(); ++i) {
    const Section& s = p.sections[i];
    std::ostringstream who;
    who << "string.section[" << i << "] (" << s.name << ")";
    if (!(s.length_m > 0)) bad(who.str() + ": length_m must be > 0");
    if (!(s.od_m > 0)) bad(who.str() + ": od_m must be > 0");
    if (!(s.id_m >= 0) || !(s.id_m < s.od_m))
      bad(who.str() + ": id_m must satisfy 0 <= id_m < od_m (ID >= OD leaves no wall)");
    if (!(s.youngs_modulus_Pa > 0) || !(s.shear_modulus_Pa > 0) || !(s.density_kg_m3 > 0))
      bad(who.str() + ": E, G and density must be > 0");
    if (!(s.max_element_m > 0)) bad(who.str() + ": max_element_m must be > 0");
  }
  double nodes = 1;
  for (const Section& s : p.sections) nodes += element_count(s);
  if (!(nodes <= kMaxNodes)) {
    std::ostringstream m;
    m << "string: " << nodes << " nodes (length_m / max_element_m summed over the sections); at most "
      << kMaxNodes << " are allowed";
    bad(m.str());
  }
  if (!(p.bit.radius_m > 0)) bad("bit.radius_m must be > 0");
  if (p.bit.blades < 1) bad("bit.blades must be >= 1");
}

double element_count(const Section& s) {
  return std::max(1.0, std::ceil(s.length_m / s.max_element_m - 1e-9));
}

StringFE discretise(const StringParams& p) {
  validate(p);
  // Node positions: each section split into ceil(L / max_element) equal elements.
  std::vector<double> z{0.0};
  std::vector<int> sec;
  for (std::size_t s = 0; s < p.sections.size(); ++s) {
    const Section& S = p.sections[s];
    const int ne = static_cast<int>(element_count(S));  // validate() bounded the total
    for (int e = 0; e < ne; ++e) {
      z.push_back(z.back() + S.length_m / ne);
      sec.push_back(static_cast<int>(s));
    }
  }
  const int n = static_cast<int>(z.size());
  StringFE fe;
  fe.section_of_element = sec;
  for (BarModel* b : {&fe.torsion, &fe.axial}) {
    b->z_m = Eigen::Map<Eigen::VectorXd>(z.data(), n);
    b->K = Eigen::MatrixXd::Zero(n, n);
    b->M = Eigen::MatrixXd::Zero(n, n);
    b->node_length_m = Eigen::VectorXd::Zero(n);
    b->weight_N = Eigen::VectorXd::Zero(n);
  }
  const double g = p.axial.gravity_m_s2;
  for (int e = 0; e + 1 < n; ++e) {
    const Section& S = p.sections[sec[e]];
    const double L = z[e + 1] - z[e];
    const double J = S.polar_moment_m4(), A = S.area_m2();
    const double kt = S.shear_modulus_Pa * J / L, ka = S.youngs_modulus_Pa * A / L;
    const double mt = S.density_kg_m3 * J * L, ma = S.density_kg_m3 * A * L;
    // Buoyancy factor of a vertical string in mud (open-ended pipe): 1 − ρ_mud/ρ_steel.
    const double buoy = 1.0 - p.axial.mud_density_kg_m3 / S.density_kg_m3;
    auto stamp = [&](BarModel& b, double k, double m) {
      b.K(e, e) += k; b.K(e + 1, e + 1) += k; b.K(e, e + 1) -= k; b.K(e + 1, e) -= k;
      if (p.mass == MassModel::Lumped) {
        b.M(e, e) += m / 2; b.M(e + 1, e + 1) += m / 2;
      } else {
        b.M(e, e) += m / 3; b.M(e + 1, e + 1) += m / 3; b.M(e, e + 1) += m / 6; b.M(e + 1, e) += m / 6;
      }
      b.node_length_m[e] += L / 2; b.node_length_m[e + 1] += L / 2;
    };
    stamp(fe.torsion, kt, mt);
    stamp(fe.axial, ka, ma);
    fe.axial.weight_N[e] += ma * g * buoy / 2;
    fe.axial.weight_N[e + 1] += ma * g * buoy / 2;
  }
  if (p.top.mode == TopMode::PI) fe.torsion.M(0, 0) += p.top.inertia_kg_m2;
  if (p.axial.mode == AxialMode::HookLoad) fe.axial.M(0, 0) += p.axial.top_mass_kg;
  fe.torsion.M(n - 1, n - 1) += p.bit.inertia_kg_m2;
  fe.axial.M(n - 1, n - 1) += p.bit.mass_kg;
  fe.axial.weight_N[n - 1] += p.bit.mass_kg * g;
  return fe;
}

Modes modal_analysis(const Eigen::MatrixXd& K, const Eigen::MatrixXd& M, int first) {
  const int n = static_cast<int>(K.rows()) - first;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(
      K.block(first, first, n, n), M.block(first, first, n, n));
  if (es.info() != Eigen::Success) throw std::runtime_error("modal analysis: eigen solver failed");
  Modes m;
  m.omega_rad_s = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  m.shapes = es.eigenvectors();  // Eigen normalises to Φᵀ M Φ = I
  // Sign convention: positive bit amplitude.
  for (int k = 0; k < n; ++k)
    if (m.shapes(n - 1, k) < 0) m.shapes.col(k) *= -1.0;
  m.bit_amplitude = m.shapes.row(n - 1).transpose();
  return m;
}

Eigen::MatrixXd modal_damping_matrix(const Eigen::MatrixXd& K, const Eigen::MatrixXd& M,
                                     const std::vector<double>& ratios) {
  const Modes m = modal_analysis(K, M, 0);
  const int n = static_cast<int>(K.rows());
  // Rigid modes: ω below 1e-6 of the highest frequency.
  const double tol = 1e-6 * m.omega_rad_s.maxCoeff();
  Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
  int elastic = 0;
  for (int k = 0; k < n; ++k) {
    if (m.omega_rad_s[k] <= tol) continue;
    const double z = ratios.empty() ? 0.0
                                    : ratios[std::min<std::size_t>(elastic, ratios.size() - 1)];
    d[k] = 2.0 * z * m.omega_rad_s[k];
    ++elastic;
  }
  const Eigen::MatrixXd MPhi = M * m.shapes;
  return MPhi * d.asDiagonal() * MPhi.transpose();
}

}  // namespace drillsim::ds
