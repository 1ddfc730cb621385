#include "drillsim/drillstring/string_model.hpp"

#include <Eigen/Eigenvalues>
#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/MatOp/SymShiftInvert.h>
#include <Spectra/SymGEigsShiftSolver.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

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

// The descriptor tables: case keys, units, case defaults, the allowed ranges validate() checks
// and the one-line docs of docs/CASES.md.

const params::Descriptor<Section>& Section::descriptor() {
  using P = Section;
  static const params::Descriptor<P> d{
      "section.",
      {params::text<&P::name>("name", "section", "label, e.g. drill pipe, HWDP, collars"),
       params::real<&P::length_m>("length_m", "m", 100.0, 0, 2e4, "section length", true),
       params::real<&P::od_m>("od_m", "m", 0.127, 0, 1.0, "outer diameter", true),
       params::real<&P::id_m>("id_m", "m", 0.1086, 0, 1.0, "inner diameter (must be < od_m)"),
       params::real<&P::youngs_modulus_Pa>("youngs_modulus_Pa", "Pa", 210e9, 1e9, 1e12, "Young's modulus E"),
       params::real<&P::shear_modulus_Pa>("shear_modulus_Pa", "Pa", 80.8e9, 1e9, 1e12, "shear modulus G"),
       params::real<&P::density_kg_m3>("density_kg_m3", "kg/m3", 7850.0, 0, 3e4, "material density", true),
       params::real<&P::max_element_m>("max_element_m", "m", 10.0, 0, 1e3,
                                       "largest element length (HFTO: keep BHA elements <= 1 m)", true),
       params::real<&P::yield_strength_Pa>("yield_strength_Pa", "Pa", 517e6, 1e6, 1e10,
                                           "minimum yield strength for the torsional yield check (default: API 5DP grade "
                                           "E-75, 517 MPa; S-135: 931 MPa)")}};
  return d;
}

const params::Descriptor<StringParams>& StringParams::descriptor() {
  using P = StringParams;
  static const params::Descriptor<P> d{
      "string.",
      {params::enumeration<&P::mass>(
          "mass", "lumped", std::vector<std::pair<std::string, MassModel>>{{"lumped", MassModel::Lumped}, {"consistent", MassModel::Consistent}},
          "element mass matrix: lumped (banded Jacobian) or consistent (dense)")}};
  return d;
}

const params::Descriptor<TopDrive>& TopDrive::descriptor() {
  using P = TopDrive;
  static const params::Descriptor<P> d{
      "top_drive.",
      {params::enumeration<&P::mode>("mode", "pi",
                                     std::vector<std::pair<std::string, TopMode>>{{"pi", TopMode::PI}, {"prescribed", TopMode::Prescribed}},
                                     "speed control at the top"),
       // The operating point (rpm here, wob_N and top_velocity_m_s of Axial): scenes set it from
       // their own tables (bit_compare.rpm, the stability maps), so only the case checks its range.
       params::real<&P::rpm>("rpm", "rev/min", 120.0, 0, 1000.0, "reference (set-point) speed", true).unchecked(),
       params::real<&P::inertia_kg_m2>("inertia_kg_m2", "kg m2", 500.0, 0, 1e5, "rotor inertia (pi mode)"),
       params::real<&P::kp_N_m_s>("kp_N_m_s", "N m s/rad", 1000.0, 0, 1e7, "proportional gain (pi mode)"),
       params::real<&P::ki_N_m>("ki_N_m", "N m/rad", 5000.0, 0, 1e8, "integral gain (pi mode)", true)}};
  return d;
}

const params::Descriptor<Axial>& Axial::descriptor() {
  using P = Axial;
  using M = AxialMode;
  static const params::Descriptor<P> d{
      "axial.",
      {params::enumeration<&P::mode>(
           "mode", "constant_wob",
           std::vector<std::pair<std::string, M>>{{"constant_wob", M::ConstantWob}, {"hook_load", M::HookLoad}, {"top_velocity", M::TopVelocity}},
           "constant_wob: no axial DOFs; hook_load: force at the top set for wob_N; top_velocity: prescribed block speed"),
       params::real<&P::wob_N>("wob_N", "N", 100e3, 0, 2e6, "weight on bit in steady drilling").unchecked(),
       params::real<&P::top_velocity_m_s>("top_velocity_m_s", "m/s", 0.003, 0, 1.0, "block speed (top_velocity mode)")
           .unchecked(),
       params::real<&P::top_mass_kg>("top_mass_kg", "kg", 10e3, 0, 1e6, "travelling block + top drive (hook_load)"),
       params::real<&P::gravity_m_s2>("gravity_m_s2", "m/s2", 9.81, 0, 20.0, "gravity (vertical well)"),
       params::real<&P::mud_density_kg_m3>("mud_density_kg_m3", "kg/m3", 1200.0, 0, 3000.0, "mud density (buoyancy)")}};
  return d;
}

const params::Descriptor<Bit>& Bit::descriptor() {
  using P = Bit;
  static const params::Descriptor<P> d{
      "bit.",
      {params::real<&P::radius_m>("radius_m", "m", 0.108, 0, 1.0, "bit radius (8.5 in bit: 0.108 m)", true),
       params::real<&P::inertia_kg_m2>("inertia_kg_m2", "kg m2", 2.0, 0, 1e4, "bit inertia added at the bit node"),
       params::real<&P::mass_kg>("mass_kg", "kg", 100.0, 0, 1e5, "bit mass added at the bit node"),
       params::integer<&P::blades>("blades", 5, 1, 20, "number of blades (regenerative delay 2pi/N)")}};
  return d;
}

const params::Descriptor<Damping>& Damping::descriptor() {
  using P = Damping;
  static const params::Descriptor<P> d{
      "damping.",
      {params::real_list<&P::torsional_ratios>("torsional_ratios", "-", {0.01}, 0, 1, 1, 1000,
                                                "torsional modal damping ratios (last repeats); rayleigh uses the first"),
       params::real_list<&P::axial_ratios>("axial_ratios", "-", {0.02}, 0, 1, 1, 1000, "axial modal damping ratios"),
       params::real<&P::torsional_viscous_N_m_s>("torsional_viscous_N_m_s", "N m s/m", 0.0, 0, 1e4,
                                                 "distributed mud damping per metre"),
       params::real<&P::axial_viscous_N_s_m2>("axial_viscous_N_s_m2", "N s/m2", 0.0, 0, 1e5,
                                              "distributed axial damping per metre")}};
  return d;
}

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
  // The described ranges (after the checks above, whose messages say why).
  for (std::size_t i = 0; i < p.sections.size(); ++i)
    check_fields(p.sections[i], Section::descriptor(), "string.section[" + std::to_string(i) + "].");
  check_fields(p, StringParams::descriptor(), StringParams::descriptor().prefix);
  check_fields(p.top, TopDrive::descriptor(), TopDrive::descriptor().prefix);
  check_fields(p.axial, Axial::descriptor(), Axial::descriptor().prefix);
  check_fields(p.bit, Bit::descriptor(), Bit::descriptor().prefix);
  check_fields(p.damping, Damping::descriptor(), Damping::descriptor().prefix);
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
  std::vector<Eigen::Triplet<double>> kt_t, mt_t, ka_t, ma_t;
  for (auto* v : {&kt_t, &mt_t, &ka_t, &ma_t}) v->reserve(4 * static_cast<std::size_t>(n));
  for (BarModel* b : {&fe.torsion, &fe.axial}) {
    b->z_m = Eigen::Map<Eigen::VectorXd>(z.data(), n);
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
    auto stamp = [&](BarModel& b, std::vector<Eigen::Triplet<double>>& Kt,
                     std::vector<Eigen::Triplet<double>>& Mt, double k, double m) {
      Kt.emplace_back(e, e, k); Kt.emplace_back(e + 1, e + 1, k);
      Kt.emplace_back(e, e + 1, -k); Kt.emplace_back(e + 1, e, -k);
      if (p.mass == MassModel::Lumped) {
        Mt.emplace_back(e, e, m / 2); Mt.emplace_back(e + 1, e + 1, m / 2);
      } else {
        Mt.emplace_back(e, e, m / 3); Mt.emplace_back(e + 1, e + 1, m / 3);
        Mt.emplace_back(e, e + 1, m / 6); Mt.emplace_back(e + 1, e, m / 6);
      }
      b.node_length_m[e] += L / 2; b.node_length_m[e + 1] += L / 2;
    };
    stamp(fe.torsion, kt_t, mt_t, kt, mt);
    stamp(fe.axial, ka_t, ma_t, ka, ma);
    fe.axial.weight_N[e] += ma * g * buoy / 2;
    fe.axial.weight_N[e + 1] += ma * g * buoy / 2;
  }
  if (p.top.mode == TopMode::PI) mt_t.emplace_back(0, 0, p.top.inertia_kg_m2);
  if (p.axial.mode == AxialMode::HookLoad) ma_t.emplace_back(0, 0, p.axial.top_mass_kg);
  mt_t.emplace_back(n - 1, n - 1, p.bit.inertia_kg_m2);
  ma_t.emplace_back(n - 1, n - 1, p.bit.mass_kg);
  fe.axial.weight_N[n - 1] += p.bit.mass_kg * g;
  auto build = [n](Eigen::SparseMatrix<double>& A, const std::vector<Eigen::Triplet<double>>& t) {
    A.resize(n, n);
    A.setFromTriplets(t.begin(), t.end());  // duplicates are summed
    A.makeCompressed();
  };
  build(fe.torsion.K, kt_t); build(fe.torsion.M, mt_t);
  build(fe.axial.K, ka_t); build(fe.axial.M, ma_t);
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
    d[k] = 2.0 * modal_ratio(ratios, elastic) * m.omega_rad_s[k];
    ++elastic;
  }
  const Eigen::MatrixXd MPhi = M * m.shapes;
  return MPhi * d.asDiagonal() * MPhi.transpose();
}

double modal_ratio(const std::vector<double>& ratios, int elastic) {
  return ratios.empty() ? 0.0 : ratios[std::min<std::size_t>(static_cast<std::size_t>(elastic), ratios.size() - 1)];
}

namespace {
using SpMat = Eigen::SparseMatrix<double>;
SpMat free_block(const SpMat& A, int first) {
  const int n = static_cast<int>(A.rows()) - first;
  return A.block(first, first, n, n);
}
// Upper bound of ω² (Gershgorin on M⁻¹K with the diagonal of M; for a tridiagonal consistent
// mass the bound is loose by at most ~3×): the rigid-mode threshold of the sparse path.
double omega2_bound(const SpMat& K, const SpMat& M) {
  Eigen::VectorXd rs = Eigen::VectorXd::Zero(K.rows());
  for (int j = 0; j < K.outerSize(); ++j)
    for (SpMat::InnerIterator it(K, j); it; ++it) rs[it.row()] += std::abs(it.value());
  double b = 0;
  for (int i = 0; i < K.rows(); ++i) b = std::max(b, rs[i] / M.coeff(i, i));
  return (M.nonZeros() > M.rows() ? 3.0 : 1.0) * b;
}
}  // namespace

double omega_max_bound_rad_s(const SpMat& K, const SpMat& M) { return std::sqrt(omega2_bound(K, M)); }

Modes lowest_modes(const SpMat& Kfull, const SpMat& Mfull, int first, int count) {
  const SpMat K = free_block(Kfull, first), M = free_block(Mfull, first);
  const int n = static_cast<int>(K.rows());
  const int nev = std::clamp(count, 1, n - 2);
  const int ncv = std::min(n - 1, std::max(2 * nev + 1, nev + 20));
  // Shift just below 0 so that K − σM is positive definite also with a rigid mode (free top):
  // the modes nearest σ are the lowest ones. σ = −10⁻⁸ of the ω² bound keeps the shifted
  // matrix well conditioned and far below the first elastic ω².
  const double sigma = -1e-8 * omega2_bound(K, M);
  using OpType = Spectra::SymShiftInvert<double, Eigen::Sparse, Eigen::Sparse>;
  using BOpType = Spectra::SparseSymMatProd<double>;
  OpType op(K, M);
  BOpType bop(M);
  Spectra::SymGEigsShiftSolver<OpType, BOpType, Spectra::GEigsMode::ShiftInvert> es(op, bop, nev, ncv, sigma);
  es.init();
  es.compute(Spectra::SortRule::LargestMagn, 1000, 1e-12, Spectra::SortRule::SmallestAlge);
  if (es.info() != Spectra::CompInfo::Successful)
    throw std::runtime_error("modal analysis: the sparse (Lanczos) eigen solver did not converge for " +
                             std::to_string(nev) + " modes of " + std::to_string(n) + " DOFs");
  const Eigen::VectorXd lam = es.eigenvalues();
  Eigen::MatrixXd V = es.eigenvectors();
  // Ascending order.
  std::vector<int> order(static_cast<std::size_t>(lam.size()));
  for (int i = 0; i < lam.size(); ++i) order[static_cast<std::size_t>(i)] = i;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return lam[a] < lam[b]; });
  Modes m;
  m.omega_rad_s.resize(nev);
  m.shapes.resize(n, nev);
  for (int k = 0; k < nev; ++k) {
    const int j = order[static_cast<std::size_t>(k)];
    m.omega_rad_s[k] = std::sqrt(std::max(0.0, lam[j]));
    Eigen::VectorXd v = V.col(j);
    v /= std::sqrt(v.dot(M * v));  // Φᵀ M Φ = I
    if (v[n - 1] < 0) v = -v;
    m.shapes.col(k) = v;
  }
  m.bit_amplitude = m.shapes.row(n - 1).transpose();
  return m;
}

Modes string_modes(const SpMat& K, const SpMat& M, int first, int count) {
  const int n = static_cast<int>(K.rows()) - first;
  if (n <= kDenseModesMaxDofs || count >= n - 2) {
    Modes m = modal_analysis(Eigen::MatrixXd(K), Eigen::MatrixXd(M), first);
    return m;
  }
  return lowest_modes(K, M, first, count);
}

LowRankDamping low_rank_modal_damping(const SpMat& K, const SpMat& M, const std::vector<double>& ratios, int modes) {
  const int n = static_cast<int>(K.rows());
  LowRankDamping D;
  Modes m = modes >= n - 2 ? modal_analysis(Eigen::MatrixXd(K), Eigen::MatrixXd(M), 0) : lowest_modes(K, M, 0, modes);
  const int nm = static_cast<int>(m.omega_rad_s.size());
  // Rigid modes as in modal_damping_matrix: ω below 1e-6 of the highest frequency (here its bound).
  const double tol = 1e-6 * std::sqrt(omega2_bound(K, M));
  D.c = Eigen::VectorXd::Zero(nm);
  int elastic = 0;
  double zeta_last = 0, w_last = 0;
  for (int k = 0; k < nm; ++k) {
    if (m.omega_rad_s[k] <= tol) continue;
    zeta_last = modal_ratio(ratios, elastic);
    w_last = m.omega_rad_s[k];
    D.c[k] = 2.0 * zeta_last * w_last;
    ++elastic;
  }
  // Residual only when modes are left out (with every mode, K = MΦΩ²ΦᵀM and β K cancels).
  D.beta = nm < n && w_last > 0 ? 2.0 * zeta_last / w_last : 0.0;
  for (int k = 0; k < nm; ++k)
    if (m.omega_rad_s[k] > tol) D.c[k] -= D.beta * m.omega_rad_s[k] * m.omega_rad_s[k];
  D.U = M * m.shapes;
  D.omega_rad_s = m.omega_rad_s;
  D.sparse = D.beta * K;
  return D;
}

void LowRankDamping::apply(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
  const Eigen::VectorXd q = U.transpose() * x;
  y.noalias() = U * c.cwiseProduct(q);
  y += sparse * x;
}

double LowRankDamping::row_dot(int i, const Eigen::VectorXd& x) const {
  double s = rank() > 0 ? U.row(i).dot(c.cwiseProduct(U.transpose() * x)) : 0.0;
  for (Eigen::SparseMatrix<double>::InnerIterator it(sparse, i); it; ++it) s += it.value() * x[it.row()];  // symmetric
  return s;
}

double LowRankDamping::coeff(int i, int j) const {
  const double s = rank() > 0 ? (U.row(i).cwiseProduct(c.transpose())).dot(U.row(j)) : 0.0;
  return s + sparse.coeff(i, j);
}

Eigen::MatrixXd LowRankDamping::dense() const {
  Eigen::MatrixXd C = U * c.asDiagonal() * U.transpose();
  C += Eigen::MatrixXd(sparse);
  return C;
}

}  // namespace drillsim::ds
