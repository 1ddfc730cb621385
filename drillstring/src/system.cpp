#include "drillsim/drillstring/system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace drillsim::ds {

namespace {
Eigen::SparseMatrix<double> rayleigh(const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>& M,
                                     double zeta, double f1, double f2) {
  // ζ(ω) = α/(2ω) + βω/2 equal to ζ at ω1 and ω2 (Clough & Penzien, Dynamics of Structures §12).
  const double w1 = 2 * M_PI * f1, w2 = 2 * M_PI * f2;
  const double alpha = 2 * zeta * w1 * w2 / (w1 + w2), beta = 2 * zeta / (w1 + w2);
  return alpha * M + beta * K;
}
using SpMat = Eigen::SparseMatrix<double>;
SpMat block_of(const SpMat& A, int first) {
  const int n = static_cast<int>(A.rows()) - first;
  return A.block(first, first, n, n);
}

thread_local Eigen::VectorXd s_th, s_thd, s_ft, s_u, s_ud, s_fa, s_tmp;
}  // namespace

DrillStringSystem::DrillStringSystem(const StringParams& p, std::shared_ptr<const BitRockLaw> law,
                                     const ModelOptions& opt)
    : p_(p), law_(std::move(law)), opt_(opt), fe_(discretise(p)) {
  if (!law_) throw std::invalid_argument("drill string: no bit-rock law");
  if (opt_.doc == DocModel::Regenerative && !has_axial())
    throw std::invalid_argument(
        "depth_of_cut.model = regenerative needs axial DOFs (axial.mode hook_load or top_velocity)");
  if (opt_.event_stick && (has_axial() || p_.mass != MassModel::Lumped))
    throw std::invalid_argument(
        "event-driven stick needs axial.mode = constant_wob and lumped mass");
  if (opt_.doc == DocModel::Regenerative && opt_.delay_cells < 4)
    throw std::invalid_argument("depth_of_cut.cells must be >= 4");
  omega_ref_ = p_.top.omega_rad_s();
  t0_ = p_.top.mode == TopMode::Prescribed ? 1 : 0;
  if (opt_.matrices == MatrixPath::Sparse && p_.mass != MassModel::Lumped)
    throw std::invalid_argument("the sparse matrix path needs lumped mass (string.mass = \"lumped\")");
  if (opt_.damping_modes < 1) throw std::invalid_argument("damping_modes must be >= 1");
  sparse_ = opt_.matrices == MatrixPath::Sparse ||
            (opt_.matrices == MatrixPath::Auto && p_.mass == MassModel::Lumped &&
             fe_.nodes() - t0_ > kDenseModesMaxDofs);
  a0_ = p_.axial.mode == AxialMode::TopVelocity ? 1 : 0;
  build_layout();
  build_damping();
  compute_operating_point();
}

void DrillStringSystem::build_layout() {
  const int N = nodes();
  tidx_.assign(N, -1);
  aidx_.assign(N, -1);
  int k = 0;
  for (int i = 0; i < N; ++i) {
    if (i >= t0_) { tidx_[i] = k; k += 2; }
    if (has_axial() && i >= a0_) { aidx_[i] = k; k += 2; }
  }
  didx0_ = k;
  n_ = k + delay_cells();
}

void DrillStringSystem::build_damping() {
  const int N = nodes(), nt = N - t0_;
  Kt_ = block_of(fe_.torsion.K, t0_);
  const SpMat Mt = block_of(fe_.torsion.M, t0_);
  const auto& d = p_.damping;
  const double zt = d.torsional_ratios.empty() ? 0.0 : d.torsional_ratios.front();
  auto damping = [&](const SpMat& K, const SpMat& M, const std::vector<double>& ratios, double z,
                     Eigen::MatrixXd& dense, LowRankDamping& lr) {
    if (!lr_damping()) {
      dense = modal_damping_matrix(Eigen::MatrixXd(K), Eigen::MatrixXd(M), ratios);
    } else if (opt_.damping == DampingModel::Modal) {
      lr = low_rank_modal_damping(K, M, ratios, opt_.damping_modes);
    } else {
      lr = LowRankDamping{};
      lr.sparse = rayleigh(K, M, z, opt_.rayleigh_f1_Hz, opt_.rayleigh_f2_Hz);
      lr.U.resize(K.rows(), 0);
    }
  };
  damping(Kt_, Mt, d.torsional_ratios, zt, Ct_, Ct_lr_);
  (void)nt;
  // Eigen's default-constructed LDLT leaves its status unset and copying the system (the
  // stability analyzer keeps a copy) would read it (UBSan): factor an empty matrix when unused.
  Mt_ldlt_.compute(Eigen::MatrixXd());
  Ma_ldlt_.compute(Eigen::MatrixXd());
  if (p_.mass == MassModel::Lumped) Mt_diag_inv_ = Eigen::VectorXd(Mt.diagonal()).cwiseInverse();
  else Mt_ldlt_.compute(Eigen::MatrixXd(Mt));
  if (has_axial()) {
    Ka_ = block_of(fe_.axial.K, a0_);
    const SpMat Ma = block_of(fe_.axial.M, a0_);
    const double za = d.axial_ratios.empty() ? 0.0 : d.axial_ratios.front();
    damping(Ka_, Ma, d.axial_ratios, za, Ca_, Ca_lr_);
    if (p_.mass == MassModel::Lumped) Ma_diag_inv_ = Eigen::VectorXd(Ma.diagonal()).cwiseInverse();
    else Ma_ldlt_.compute(Eigen::MatrixXd(Ma));
  }
}

void DrillStringSystem::apply_torsion_damping(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
  if (lr_damping()) Ct_lr_.apply(x, y);
  else y.noalias() = Ct_ * x;
}

namespace {
// Quasi-static depth of cut uses Ω_s = Ω_min + ramp(Ω − Ω_min): ≈ Ω above Ω_min, ≥ Ω_min/2 always.
double qs_omega(double w, double wmin, double* dw) {
  double dr = 0;
  const double r = smooth_ramp(w - wmin, wmin, &dr);
  if (dw) *dw = dr;
  return wmin + r;
}
}  // namespace

double DrillStringSystem::regen_gap_for_removal(double h) const {
  // Inverse of r(x) = ½(x + √(x² + w²)) (smooth_ramp): x = h − w²/(4h) for h > 0. Without
  // removal (h ≤ 0) no gap gives r(x) = h exactly; keep x = h (off bottom).
  const double w = opt_.doc_smoothing_m;
  return h > 0 && w > 0 ? h - w * w / (4 * h) : h;
}

void DrillStringSystem::steady_surface(double U, double* y) const {
  // Steady profile of the transport: linear in θ with slope −V/Ω, so the second-order upwind
  // differences are exact; s_M = U − x (the gap x = r⁻¹(h)) and s_0 = s_M + h.
  const int M = opt_.delay_cells;
  const double h = omega_ref_ > 0 ? 2.0 * M_PI * v_ref_ / (p_.bit.blades * omega_ref_) : 0.0;
  const double sM = U - regen_gap_for_removal(h);
  for (int j = 1; j <= M; ++j) y[delay_index(j - 1)] = sM + h * (M - j) / M;
}

void DrillStringSystem::compute_operating_point() {
  OperatingPoint& op = op_;
  const double W = omega_ref_;
  op.omega_rad_s = W;
  const double nl = 2.0 * M_PI;
  const bool regen = opt_.doc == DocModel::Regenerative;
  const double nb = p_.bit.blades;
  if (p_.axial.mode == AxialMode::TopVelocity) {
    op.rop_m_s = p_.axial.top_velocity_m_s;
    const double ws = opt_.doc == DocModel::QuasiStatic ? qs_omega(W, opt_.omega_min_rad_s, nullptr) : W;
    op.doc_m = nl * op.rop_m_s / ws;
    // Regenerative: each blade removes h = 2πV/(NΩ); the smoothed surface update removes
    // r(U − s_M) (smooth_ramp), so the gap that loads the bit is r⁻¹(h), slightly below h.
    if (regen) op.doc_m = nb * regen_gap_for_removal(op.doc_m / nb);
    const BitLoad L = law_->evaluate(W, op.doc_m);
    op.wob_N = L.wob_N;
    op.tob_N_m = L.tob_N_m;
  } else {
    op.wob_N = p_.axial.wob_N;
    const auto a = law_->at_wob(W, op.wob_N);
    op.doc_m = a.doc_m;
    op.tob_N_m = a.tob_N_m;
    const double ws = (has_axial() && opt_.doc == DocModel::QuasiStatic)
                          ? qs_omega(W, opt_.omega_min_rad_s, nullptr) : W;
    // Regenerative: the bit advances by what each blade removes, r(d/N) per blade.
    const double removed = regen ? nb * smooth_ramp(op.doc_m / nb, opt_.doc_smoothing_m) : op.doc_m;
    op.rop_m_s = std::max(0.0, removed) * ws / nl;
  }
  op.dT_domega_at_wob = law_->at_wob(W, op.wob_N).dT_domega;
  v_ref_ = has_axial() ? op.rop_m_s : 0.0;
  const double ct = p_.damping.torsional_viscous_N_m_s, ca = p_.damping.axial_viscous_N_s_m2;
  op.top_torque_N_m = op.tob_N_m + ct * fe_.torsion.node_length_m.sum() * W;
  op.hook_load_N = fe_.axial.weight_N.sum() - op.wob_N - ca * fe_.axial.node_length_m.sum() * v_ref_;
}

double DrillStringSystem::node_omega(const double* y, int node) const {
  return (tidx_[node] < 0 ? 0.0 : y[tidx_[node] + 1]) + omega_ref_;
}
double DrillStringSystem::node_axial_velocity(const double* y, int node) const {
  return (aidx_[node] < 0 ? 0.0 : y[aidx_[node] + 1]) + v_ref_;
}

double DrillStringSystem::doc(const double* y) const { return std::max(0.0, doc_signed(y)); }

double DrillStringSystem::doc_signed(const double* y) const {
  const int b = nodes() - 1;
  const double w = node_omega(y, b);
  switch (p_.axial.mode == AxialMode::ConstantWob ? -1 : static_cast<int>(opt_.doc)) {
    case -1: return law_->doc_for_wob(w, p_.axial.wob_N);
    case static_cast<int>(DocModel::QuasiStatic):
      return 2.0 * M_PI * node_axial_velocity(y, b) / qs_omega(w, opt_.omega_min_rad_s, nullptr);
    default:
      return p_.bit.blades * (y[aidx_[b]] - y[delay_index(opt_.delay_cells - 1)]);
  }
}

BitLoad DrillStringSystem::bit_load(const double* y) const {
  const int b = nodes() - 1;
  const double w = node_omega(y, b);
  if (!has_axial()) {
    const auto a = law_->at_wob_sliding(w, p_.axial.wob_N, law_direction());
    BitLoad L;
    L.tob_N_m = a.tob_N_m;
    L.wob_N = std::max(0.0, p_.axial.wob_N);
    L.dT_domega = a.dT_domega;
    return L;
  }
  return law_->evaluate_sliding(w, doc_signed(y), law_direction());
}

double DrillStringSystem::string_torque_on_bit(const double* y) const {
  const int N = nodes(), nt = N - t0_;
  double kt = 0.0, ct = 0.0;
  const int b = N - 1, lb = nt - 1;
  kt += fe_.torsion.K.coeff(b, b) * y[tidx_[b]];
  if (b - 1 >= t0_) kt += fe_.torsion.K.coeff(b, b - 1) * y[tidx_[b - 1]];
  if (lr_damping()) {
    Eigen::VectorXd thd(nt);
    for (int j = 0; j < nt; ++j) thd[j] = y[tidx_[t0_ + j] + 1];
    ct = Ct_lr_.row_dot(lb, thd);
  } else {
    for (int j = 0; j < nt; ++j) ct += Ct_(lb, j) * y[tidx_[t0_ + j] + 1];
  }
  return -kt - ct - p_.damping.torsional_viscous_N_m_s * fe_.torsion.node_length_m[b] * node_omega(y, b);
}

double DrillStringSystem::top_torque(const double* y) const {
  if (p_.top.mode != TopMode::PI) {
    // Prescribed speed: the torque the drive applies = elastic torque of the first element.
    return fe_.torsion.K.coeff(0, 1) * (0.0 - y[tidx_[1]]) * -1.0;
  }
  return -p_.top.kp_N_m_s * y[tidx_[0] + 1] - p_.top.ki_N_m * y[tidx_[0]];
}

void DrillStringSystem::rhs(double /*t*/, const double* y, double* yd) const {
  const int N = nodes(), nt = N - t0_, b = N - 1;
  Eigen::VectorXd &th = s_th, &thd = s_thd, &ft = s_ft;
  th.resize(nt); thd.resize(nt); ft.resize(nt); s_tmp.resize(std::max(nt, N));
  for (int i = 0; i < nt; ++i) {
    th[i] = y[tidx_[t0_ + i]];
    thd[i] = y[tidx_[t0_ + i] + 1];
  }
  // Torsion forces on free nodes.
  ft.noalias() = -(Kt_ * th);
  if (lr_damping()) {
    s_tmp.resize(nt);
    Ct_lr_.apply(thd, s_tmp);
    ft -= s_tmp;
  } else {
    ft.noalias() -= Ct_ * thd;
  }
  const double ct = p_.damping.torsional_viscous_N_m_s;
  if (ct != 0.0)
    for (int i = 0; i < nt; ++i) ft[i] -= ct * fe_.torsion.node_length_m[t0_ + i] * (thd[i] + omega_ref_);
  if (p_.top.mode == TopMode::PI) ft[0] += -p_.top.kp_N_m_s * thd[0] - p_.top.ki_N_m * th[0];
  const BitLoad L = bit_load(y);
  if (!stuck_) ft[nt - 1] -= L.tob_N_m;
  Eigen::VectorXd acc = p_.mass == MassModel::Lumped ? Eigen::VectorXd(ft.cwiseProduct(Mt_diag_inv_))
                                                       : Eigen::VectorXd(Mt_ldlt_.solve(ft));
  if (stuck_) acc[nt - 1] = 0.0;
  for (int i = 0; i < nt; ++i) {
    yd[tidx_[t0_ + i]] = thd[i];
    yd[tidx_[t0_ + i] + 1] = acc[i];
  }
  if (has_axial()) {
    const int na = N - a0_;
    Eigen::VectorXd &u = s_u, &ud = s_ud, &fa = s_fa;
    u.resize(na); ud.resize(na); fa.resize(na);
    for (int i = 0; i < na; ++i) {
      u[i] = y[aidx_[a0_ + i]];
      ud[i] = y[aidx_[a0_ + i] + 1];
    }
    fa = fe_.axial.weight_N.tail(na);
    fa.noalias() -= Ka_ * u;
    s_tmp.resize(na);
    if (lr_damping()) Ca_lr_.apply(ud, s_tmp);
    else s_tmp.noalias() = Ca_ * ud;
    fa -= s_tmp;
    const double ca = p_.damping.axial_viscous_N_s_m2;
    if (ca != 0.0)
      for (int i = 0; i < na; ++i) fa[i] -= ca * fe_.axial.node_length_m[a0_ + i] * (ud[i] + v_ref_);
    if (p_.axial.mode == AxialMode::HookLoad) fa[0] -= op_.hook_load_N;
    fa[na - 1] -= L.wob_N;
    Eigen::VectorXd aacc = p_.mass == MassModel::Lumped ? Eigen::VectorXd(fa.cwiseProduct(Ma_diag_inv_))
                                                          : Eigen::VectorXd(Ma_ldlt_.solve(fa));
    for (int i = 0; i < na; ++i) {
      yd[aidx_[a0_ + i]] = ud[i];
      yd[aidx_[a0_ + i] + 1] = aacc[i];
    }
  }
  if (delay_cells() > 0) {
    // Rock surface behind a blade, relative to the steady descent: ŝ = s − V_ref t, so
    // ∂ŝ/∂t = −Ω⁺ ∂ŝ/∂θ − V_ref. Backward rotation does not transport the surface.
    const int M = opt_.delay_cells;
    const double dth = 2.0 * M_PI / p_.bit.blades / M;
    const double wplus = std::max(0.0, node_omega(y, b));
    const double U = y[aidx_[b]];
    auto s = [&](int j) { return y[delay_index(j - 1)]; };  // cells 1..M
    const double sM = s(M);
    const double s0 = sM + smooth_ramp(U - sM, opt_.doc_smoothing_m);
    for (int j = 1; j <= M; ++j) {
      const double sj = s(j), sm1 = j >= 2 ? s(j - 1) : s0;
      const double grad = j == 1 ? (sj - s0) / dth
                                 : (3 * sj - 4 * sm1 + (j >= 3 ? s(j - 2) : s0)) / (2 * dth);
      yd[delay_index(j - 1)] = -wplus * grad - v_ref_;
    }
  }
}

bool DrillStringSystem::jacobian(double /*t*/, const double* y, Eigen::MatrixXd& J) const {
  jacobian_impl(y, J, true);
  return true;
}

void DrillStringSystem::jacobian_without_bit(const double* y, Eigen::MatrixXd& J) const {
  jacobian_impl(y, J, false);
}

std::vector<DrillStringSystem::BitSensitivity> DrillStringSystem::bit_sensitivity(const double* y) const {
  const int b = nodes() - 1;
  const double w = node_omega(y, b);
  if (!has_axial())
    return {{tidx_[b] + 1, law_->at_wob_sliding(w, p_.axial.wob_N, law_direction()).dT_domega, 0.0}};
  const BitLoad L = law_->evaluate_sliding(w, doc_signed(y), law_direction());
  if (opt_.doc == DocModel::QuasiStatic) {
    double dws = 0;
    const double ws = qs_omega(w, opt_.omega_min_rad_s, &dws);
    const double Vb = node_axial_velocity(y, b);
    const double dd_dw = -2 * M_PI * Vb * dws / (ws * ws), dd_dv = 2 * M_PI / ws;
    return {{tidx_[b] + 1, L.dT_domega + L.dT_ddoc * dd_dw, L.dW_domega + L.dW_ddoc * dd_dw},
            {aidx_[b] + 1, L.dT_ddoc * dd_dv, L.dW_ddoc * dd_dv}};
  }
  const double nb = p_.bit.blades;
  const int sM = delay_index(opt_.delay_cells - 1);
  return {{tidx_[b] + 1, L.dT_domega, L.dW_domega},
          {aidx_[b], L.dT_ddoc * nb, L.dW_ddoc * nb},
          {sM, -L.dT_ddoc * nb, -L.dW_ddoc * nb}};
}

Eigen::VectorXd DrillStringSystem::unit_bit_torque_response() const {
  const int N = nodes(), nt = N - t0_;
  Eigen::VectorXd f = Eigen::VectorXd::Zero(nt);
  f[nt - 1] = -1.0;
  const Eigen::VectorXd a = p_.mass == MassModel::Lumped ? Eigen::VectorXd(f.cwiseProduct(Mt_diag_inv_))
                                                         : Eigen::VectorXd(Mt_ldlt_.solve(f));
  Eigen::VectorXd r = Eigen::VectorXd::Zero(n_);
  for (int i = 0; i < nt; ++i) r[tidx_[t0_ + i] + 1] = a[i];
  return r;
}

Eigen::VectorXd DrillStringSystem::unit_wob_response() const {
  Eigen::VectorXd r = Eigen::VectorXd::Zero(n_);
  if (!has_axial()) return r;
  const int N = nodes(), na = N - a0_;
  Eigen::VectorXd f = Eigen::VectorXd::Zero(na);
  f[na - 1] = -1.0;
  const Eigen::VectorXd a = p_.mass == MassModel::Lumped ? Eigen::VectorXd(f.cwiseProduct(Ma_diag_inv_))
                                                         : Eigen::VectorXd(Ma_ldlt_.solve(f));
  for (int i = 0; i < na; ++i) r[aidx_[a0_ + i] + 1] = a[i];
  return r;
}

void DrillStringSystem::set_operating_point(double rpm, double wob_N, double top_velocity_m_s) {
  p_.top.rpm = rpm;
  p_.axial.wob_N = wob_N;
  p_.axial.top_velocity_m_s = top_velocity_m_s;
  omega_ref_ = p_.top.omega_rad_s();
  compute_operating_point();
}

Eigen::VectorXd DrillStringSystem::linearisation_state() const {
  Eigen::VectorXd y = Eigen::VectorXd::Zero(n_);
  if (delay_cells() > 0) steady_surface(0.0, y.data());
  return y;
}

void DrillStringSystem::jacobian_impl(const double* y, Eigen::MatrixXd& J, bool with_bit) const {
  jacobian_entries(y, with_bit, true, [&J](int r, int c, double v) { J(r, c) += v; });
}

bool DrillStringSystem::sparse_jacobian(double /*t*/, const double* y, std::vector<Eigen::Triplet<double>>& J) const {
  if (!sparse_ && bandwidth().first < 0) return false;
  J.clear();
  jacobian_entries(y, true, false, [&J](int r, int c, double v) { J.emplace_back(r, c, v); });
  return true;
}

template <class Add>
void DrillStringSystem::jacobian_entries(const double* y, bool with_bit, bool low_rank, Add&& add) const {
  const int N = nodes(), nt = N - t0_, b = N - 1;
  // dθ/dt = θ̇, du/dt = u̇
  for (int i = t0_; i < N; ++i) add(tidx_[i], tidx_[i] + 1, 1.0);
  if (has_axial())
    for (int i = a0_; i < N; ++i) add(aidx_[i], aidx_[i] + 1, 1.0);
  const double w = node_omega(y, b);
  std::vector<std::pair<int, double>> dT, dW;
  if (with_bit)
    for (const auto& bs : bit_sensitivity(y)) {
      dT.push_back({bs.column, bs.dT});
      if (has_axial()) dW.push_back({bs.column, bs.dW});
    }
  // Acceleration rows = M⁻¹ × force Jacobian, with dF/dq = −K (− k_i at a PI top),
  // dF/dq̇ = −C − c ℓ (− k_p at a PI top) and the bit columns −∂(TOB or WOB)/∂y on the last row.
  // C: dense modal matrix (dense path; without low_rank only its entries next to the
  // diagonal, the ones a band Newton matrix holds), or LowRankDamping (its sparse part always,
  // its low-rank part U diag(c) Uᵀ when low_rank is set: a dense block).
  auto put_rows = [&](const std::vector<int>& idx, int first, int n, const SpMat& K, const Eigen::MatrixXd& Cd,
                      const LowRankDamping& Cl, const Eigen::VectorXd& visc, double kq0, double kqd0,
                      const std::vector<std::pair<int, double>>& dB, const Eigen::VectorXd& minv,
                      const Eigen::LDLT<Eigen::MatrixXd>& ldlt, bool freeze_last) {
    const bool lr = lr_damping();
    auto Fq = [&](int i, int j) {
      double v = std::abs(i - j) <= 1 ? -K.coeff(i, j) : 0.0;
      if (i == 0 && j == 0) v -= kq0;
      return v;
    };
    auto Fqd_diag = [&](int i) { return -(visc[first + i] + (i == 0 ? kqd0 : 0.0)); };
    if (p_.mass == MassModel::Lumped) {
      Eigen::MatrixXd UC;  // rows of U diag(c), for the low-rank block
      if (lr && low_rank && Cl.rank() > 0) UC = Cl.U * Cl.c.asDiagonal();
      for (int i = 0; i < n; ++i) {
        if (freeze_last && i == n - 1) continue;
        const int r = idx[first + i] + 1;
        for (int j = std::max(0, i - 1); j <= std::min(n - 1, i + 1); ++j) add(r, idx[first + j], minv[i] * Fq(i, j));
        add(r, idx[first + i] + 1, minv[i] * Fqd_diag(i));
        if (!lr) {
          const int j0 = low_rank ? 0 : std::max(0, i - 1), j1 = low_rank ? n - 1 : std::min(n - 1, i + 1);
          for (int j = j0; j <= j1; ++j) add(r, idx[first + j] + 1, -minv[i] * Cd(i, j));
        } else {
          for (SpMat::InnerIterator it(Cl.sparse, i); it; ++it)  // symmetric: column i = row i
            add(r, idx[first + static_cast<int>(it.row())] + 1, -minv[i] * it.value());
          if (UC.size() > 0) {
            const Eigen::VectorXd row = Cl.U * UC.row(i).transpose();
            for (int j = 0; j < n; ++j) add(r, idx[first + j] + 1, -minv[i] * row[j]);
          }
        }
        if (i == n - 1)
          for (const auto& c : dB) add(r, c.first, -minv[i] * c.second);
      }
      return;
    }
    // Consistent mass (dense path only): M⁻¹ couples every row.
    const Eigen::MatrixXd C = lr ? Cl.dense() : Cd;
    Eigen::MatrixXd F = Eigen::MatrixXd::Zero(n, 2 * n + static_cast<int>(dB.size()));
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        F(i, j) = Fq(i, j);
        F(i, n + j) = -C(i, j) + (i == j ? Fqd_diag(i) : 0.0);
      }
    for (std::size_t k = 0; k < dB.size(); ++k) F(n - 1, 2 * n + k) = -dB[k].second;
    const Eigen::MatrixXd A = ldlt.solve(F);
    for (int i = 0; i < n; ++i) {
      const int r = idx[first + i] + 1;
      for (int j = 0; j < n; ++j) {
        add(r, idx[first + j], A(i, j));
        add(r, idx[first + j] + 1, A(i, n + j));
      }
      for (std::size_t k = 0; k < dB.size(); ++k) add(r, dB[k].first, A(i, 2 * n + k));
    }
  };
  const bool pi = p_.top.mode == TopMode::PI;
  const Eigen::VectorXd visc_t = p_.damping.torsional_viscous_N_m_s * fe_.torsion.node_length_m;
  put_rows(tidx_, t0_, nt, Kt_, Ct_, Ct_lr_, visc_t, pi ? p_.top.ki_N_m : 0.0,
           pi ? p_.top.kp_N_m_s : 0.0, stuck_ ? std::vector<std::pair<int, double>>{} : dT,
           Mt_diag_inv_, Mt_ldlt_, stuck_);
  if (has_axial()) {
    const int na = N - a0_;
    const Eigen::VectorXd visc_a = p_.damping.axial_viscous_N_s_m2 * fe_.axial.node_length_m;
    put_rows(aidx_, a0_, na, Ka_, Ca_, Ca_lr_, visc_a, 0.0, 0.0, dW, Ma_diag_inv_, Ma_ldlt_, false);
  }
  if (delay_cells() > 0) {
    const int M = opt_.delay_cells;
    const double dth = 2.0 * M_PI / p_.bit.blades / M;
    const bool turning = w > 0;
    const double wplus = turning ? w : 0.0;
    const double U = y[aidx_[b]];
    const int iM = delay_index(M - 1);
    const double sM = y[iM];
    double dr = 0;
    smooth_ramp(U - sM, opt_.doc_smoothing_m, &dr);
    // ∂s0/∂U = dr, ∂s0/∂sM = 1 − dr
    auto add_s = [&](int row, int j, double c) {  // coefficient c on cell j (0 = boundary)
      if (j == 0) {
        add(row, aidx_[b], c * dr);
        add(row, iM, c * (1 - dr));
      } else {
        add(row, delay_index(j - 1), c);
      }
    };
    const double s0 = sM + smooth_ramp(U - sM, opt_.doc_smoothing_m);
    auto s = [&](int j) { return j == 0 ? s0 : y[delay_index(j - 1)]; };
    for (int j = 1; j <= M; ++j) {
      const int row = delay_index(j - 1);
      double grad;
      if (j == 1) {
        grad = (s(1) - s(0)) / dth;
        add_s(row, 1, -wplus / dth);
        add_s(row, 0, wplus / dth);
      } else {
        const int jm2 = j >= 3 ? j - 2 : 0;
        grad = (3 * s(j) - 4 * s(j - 1) + s(jm2)) / (2 * dth);
        add_s(row, j, -wplus * 3 / (2 * dth));
        add_s(row, j - 1, wplus * 4 / (2 * dth));
        add_s(row, jm2, -wplus / (2 * dth));
      }
      if (turning) add(row, tidx_[b] + 1, -grad);
    }
  }
}

std::pair<int, int> DrillStringSystem::bandwidth() const {
  if (p_.mass != MassModel::Lumped || delay_cells() > 0) return {-1, -1};
  // Node blocks of 2 (torsion) or 4 (torsion + axial) entries; neighbours couple through K.
  const int blk = has_axial() ? 4 : 2;
  return {2 * blk - 1, 2 * blk - 1};
}

void DrillStringSystem::events(double /*t*/, const double* y, double* g) const {
  const int b = nodes() - 1;
  if (!stuck_) {
    g[0] = node_omega(y, b);  // bit comes to rest
  } else {
    // Slip when the string torque exceeds what the rock holds at rest.
    g[0] = law_->static_torque_N_m(law_->doc_for_wob(0.0, p_.axial.wob_N)) -
           std::abs(string_torque_on_bit(y));
  }
}

Eigen::VectorXd DrillStringSystem::steady_state() const {
  Eigen::VectorXd y = Eigen::VectorXd::Zero(n_);
  const int N = nodes(), nt = N - t0_;
  // Torsion: (K + k_i e0 e0ᵀ) θ = −c_t ℓ Ω_ref − e_N TOB.
  Eigen::VectorXd f = -p_.damping.torsional_viscous_N_m_s * omega_ref_ *
                      fe_.torsion.node_length_m.tail(nt);
  f[nt - 1] -= op_.tob_N_m;
  if (p_.top.mode == TopMode::PI && !(p_.top.ki_N_m > 0))
    throw std::invalid_argument("top_drive.ki_N_m must be > 0 for a steady state in PI mode");
  // Tridiagonal: a sparse LDLᵀ is O(n), with one step of iterative refinement (the static twist
  // is ~10 rad while a linear-regime run perturbs it by 1e-9: the residual must be at rounding).
  const SpMat Kf = torsion_K_free();
  const Eigen::SimplicialLDLT<SpMat> tl(Kf);
  Eigen::VectorXd th = tl.solve(f);
  th += tl.solve(Eigen::VectorXd(f - Kf * th));
  for (int i = 0; i < nt; ++i) y[tidx_[t0_ + i]] = th[i];
  if (has_axial()) {
    // Axial: gauge u_0 = 0 in HookLoad (forces balance by construction of the hook load).
    const int first = std::max(a0_, 1), na = N - first;
    Eigen::VectorXd fa = fe_.axial.weight_N.tail(na) -
                         p_.damping.axial_viscous_N_s_m2 * v_ref_ * fe_.axial.node_length_m.tail(na);
    fa[na - 1] -= op_.wob_N;
    const SpMat Kaf = block_of(fe_.axial.K, first);
    const Eigen::SimplicialLDLT<SpMat> al(Kaf);
    Eigen::VectorXd u = al.solve(fa);
    u += al.solve(Eigen::VectorXd(fa - Kaf * u));
    for (int i = 0; i < na; ++i) y[aidx_[first + i]] = u[i];
    if (delay_cells() > 0) steady_surface(y[aidx_[N - 1]], y.data());
  }
  return y;
}

double DrillStringSystem::mechanical_energy(const double* y) const {
  const int N = nodes(), nt = N - t0_;
  Eigen::VectorXd th(nt), thd(nt);
  for (int i = 0; i < nt; ++i) { th[i] = y[tidx_[t0_ + i]]; thd[i] = y[tidx_[t0_ + i] + 1]; }
  const SpMat Mt = block_of(fe_.torsion.M, t0_);
  double E = 0.5 * thd.dot(Mt * thd) + 0.5 * th.dot(Kt_ * th);
  if (p_.top.mode == TopMode::PI) E += 0.5 * p_.top.ki_N_m * th[0] * th[0];
  if (has_axial()) {
    const int na = N - a0_;
    Eigen::VectorXd u(na), ud(na);
    for (int i = 0; i < na; ++i) { u[i] = y[aidx_[a0_ + i]]; ud[i] = y[aidx_[a0_ + i] + 1]; }
    const SpMat Ma = block_of(fe_.axial.M, a0_);
    E += 0.5 * ud.dot(Ma * ud) + 0.5 * u.dot(Ka_ * u);
  }
  return E;
}

SpMat DrillStringSystem::torsion_K_free() const {
  SpMat K = block_of(fe_.torsion.K, t0_);
  if (p_.top.mode == TopMode::PI) K.coeffRef(0, 0) += p_.top.ki_N_m;
  return K;
}
SpMat DrillStringSystem::torsion_M_free() const { return block_of(fe_.torsion.M, t0_); }

double blade_delay_s(int blades, double omega_rad_s) {
  return omega_rad_s > 0 && blades > 0 ? 2.0 * M_PI / (blades * omega_rad_s)
                                       : std::numeric_limits<double>::infinity();
}

int delay_cells_needed(double delay_s, double frequency_Hz, double cells_per_wavelength) {
  const double m = std::ceil(cells_per_wavelength * frequency_Hz * delay_s);
  if (!(m < 1e9)) return std::numeric_limits<int>::max();
  return std::max(4, static_cast<int>(m));
}

double torsional_mode_frequency_Hz(const DrillStringSystem& sys, int modes) {
  return torsional_mode_frequency_Hz(sys.params(), modes);
}

double torsional_mode_frequency_Hz(const StringParams& p, int modes) {
  const StringFE fe = discretise(p);
  const int t0 = p.top.mode == TopMode::Prescribed ? 1 : 0;
  SpMat K = block_of(fe.torsion.K, t0);
  if (p.top.mode == TopMode::PI) K.coeffRef(0, 0) += p.top.ki_N_m;
  const Modes m = string_modes(K, block_of(fe.torsion.M, t0), 0, std::max(modes, 1));
  const Eigen::Index k = std::clamp<Eigen::Index>(modes, 1, m.omega_rad_s.size()) - 1;
  return m.omega_rad_s[k] / (2.0 * M_PI);
}

DelayResolution delay_resolution(int blades, double rpm_min, double frequency_Hz, int cells,
                                 double cells_per_wavelength) {
  DelayResolution r;
  r.delay_s = blade_delay_s(blades, rpm_min * 2.0 * M_PI / 60.0);
  r.frequency_Hz = frequency_Hz;
  r.cells = cells;
  r.cells_needed = delay_cells_needed(r.delay_s, frequency_Hz, cells_per_wavelength);
  r.cells_per_wavelength = cells / (frequency_Hz * r.delay_s);
  r.resolved = cells >= r.cells_needed;
  return r;
}

}  // namespace drillsim::ds
