#include "drillsim/drillstring/stability.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SparseLU>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>


namespace drillsim::ds {

namespace {
using cd = std::complex<double>;
using SpMat = Eigen::SparseMatrix<double>;
using SpMatC = Eigen::SparseMatrix<cd>;
constexpr int kSparseEigsPerShift = 60;  // converged eigenvalues wanted per shift
// 1/z in plain arithmetic: the library's complex division guards against overflow and infinities
// (C99 Annex G) at several times the cost; z here is a finite difference λ − λ_k ≠ 0.
inline cd recip(cd z) {
  const double r = 1.0 / (z.real() * z.real() + z.imag() * z.imag());
  return {z.real() * r, -z.imag() * r};
}

// The operator (A − σI)⁻¹ for A = S + P Qᵀ (S sparse: the state matrix without the low-rank
// modal damping, P Qᵀ that damping), complex σ. Woodbury: (B + PQᵀ)⁻¹ = B⁻¹ − B⁻¹P
// (I + QᵀB⁻¹P)⁻¹ QᵀB⁻¹ with B = S − σI factored by sparse LU (banded fill for the string).
class LowRankShiftSolve {
 public:
  LowRankShiftSolve(const SpMat& S, const Eigen::MatrixXd& P, const Eigen::MatrixXd& Q) : S_(S), P_(P), Q_(Q) {}
  Eigen::Index rows() const { return S_.rows(); }
  bool set_shift(cd sigma) {
    SpMatC B = S_.cast<cd>();
    for (int i = 0; i < B.rows(); ++i) B.coeffRef(i, i) -= sigma;
    B.makeCompressed();
    lu_.compute(B);
    if (lu_.info() != Eigen::Success) return false;
    if (P_.cols() > 0) {
      Y_ = lu_.solve(Eigen::MatrixXcd(P_.cast<cd>()));
      Eigen::MatrixXcd cap = Q_.transpose().cast<cd>() * Y_;
      cap.diagonal().array() += 1.0;
      cap_.compute(cap);
    }
    return true;
  }
  void apply(const Eigen::VectorXcd& x, Eigen::VectorXcd& y) const {
    y = lu_.solve(x);
    if (P_.cols() > 0) y -= Y_ * cap_.solve(Eigen::VectorXcd(Q_.transpose() * y));
  }

 private:
  const SpMat& S_;
  const Eigen::MatrixXd& P_;
  const Eigen::MatrixXd& Q_;
  Eigen::SparseLU<SpMatC, Eigen::COLAMDOrdering<int>> lu_;
  Eigen::MatrixXcd Y_;
  Eigen::PartialPivLU<Eigen::MatrixXcd> cap_;
};

// Shift-invert Arnoldi (Saad, Numerical Methods for Large Eigenvalue Problems, 2nd ed., §4.3
// and §8.1) on the complex operator (A − σI)⁻¹ without restarts: the Krylov space grows until
// `want` Ritz values nearest σ have converged (residual |h_{j+1,j} y_j| ≤ tol |θ|, Gram–Schmidt
// twice). Returns the converged eigenvalues λ = σ + 1/θ, nearest first, and the radius up to
// which every eigenvalue is among them (the distance of the last converged one before the first
// unconverged, in the order of |θ|).
struct ArnoldiResult {
  std::vector<cd> lambda;
  cd nearest = 0;  ///< the Ritz value nearest σ, converged or not
  double radius = 0;
  bool converged = true;
};
ArnoldiResult shift_invert_arnoldi(const LowRankShiftSolve& op, cd sigma, int want, int max_dim, double tol) {
  const Eigen::Index n = op.rows();
  max_dim = static_cast<int>(std::min<Eigen::Index>(max_dim, n));
  Eigen::MatrixXcd V(n, max_dim + 1);
  Eigen::MatrixXcd H = Eigen::MatrixXcd::Zero(max_dim + 1, max_dim);
  // Deterministic start: a fixed pseudo-random vector (results do not depend on a seed).
  Eigen::VectorXcd v(n);
  unsigned long long st = 0x9E3779B97F4A7C15ull;
  for (Eigen::Index i = 0; i < n; ++i) {
    st = st * 6364136223846793005ull + 1442695040888963407ull;
    v[i] = cd(static_cast<double>(st >> 11) / 9007199254740992.0 - 0.5, 0.0);
  }
  V.col(0) = v / v.norm();
  ArnoldiResult res;
  Eigen::VectorXcd w;
  int next_check = want + 10;
  for (int j = 0; j < max_dim; ++j) {
    op.apply(V.col(j), w);
    for (int pass = 0; pass < 2; ++pass) {
      const Eigen::VectorXcd h = V.leftCols(j + 1).adjoint() * w;
      w.noalias() -= V.leftCols(j + 1) * h;
      H.col(j).head(j + 1) += h;
    }
    const double beta = w.norm();
    H(j + 1, j) = beta;
    const bool last = j + 1 == max_dim || beta <= 1e-300;
    if (!last) V.col(j + 1) = w / beta;
    // Convergence checks (a dense eigen solve of H each) at want + 10 and then every 30 % more.
    if (!last && j + 1 < next_check) continue;
    next_check = std::max(j + 2, static_cast<int>(1.3 * (j + 1)));
    Eigen::ComplexEigenSolver<Eigen::MatrixXcd> es(H.topLeftCorner(j + 1, j + 1), true);
    const Eigen::VectorXcd th = es.eigenvalues();
    std::vector<int> order(static_cast<std::size_t>(th.size()));
    for (int i = 0; i < th.size(); ++i) order[static_cast<std::size_t>(i)] = i;
    std::sort(order.begin(), order.end(), [&](int a, int b) { return std::abs(th[a]) > std::abs(th[b]); });
    std::vector<cd> conv;
    double radius = 0;
    if (!order.empty()) res.nearest = sigma + 1.0 / th[order[0]];
    for (int i : order) {
      const double r = beta * std::abs(es.eigenvectors()(j, i)) / es.eigenvectors().col(i).norm();
      if (!(r <= tol * std::abs(th[i]))) break;  // the first unconverged ends the trusted disc
      cd l = sigma + 1.0 / th[i];
      // A real eigenvalue keeps a rounding-level imaginary part from the complex shift.
      if (std::abs(l.imag()) <= 1e-10 * std::max(1.0, std::abs(l))) l.imag(0.0);
      conv.push_back(l);
      radius = std::abs(1.0 / th[i]);
    }
    if (static_cast<int>(conv.size()) >= want || last) {
      res.lambda = std::move(conv);
      res.radius = radius;
      res.converged = static_cast<int>(res.lambda.size()) >= want || beta <= 1e-300;
      if (beta <= 1e-300) res.radius = std::numeric_limits<double>::infinity();  // invariant subspace
      return res;
    }
  }
  return res;
}
}  // namespace


StabilityAnalyzer::StabilityAnalyzer(const DrillStringSystem& sys, const StabilityOptions& opt,
                                     int report_modes)
    : sys_(sys), opt_(opt), report_modes_(report_modes) {
  if (sys_.sparse()) {
    setup_sparse();
    return;
  }
  const Eigen::MatrixXd Kt = sys_.torsion_K_free(), Mt = sys_.torsion_M_free();
  const Modes mt = modal_analysis(Kt, Mt, 0);
  w_t_ = mt.omega_rad_s;
  phi_t_ = mt.shapes;
  const int nt = static_cast<int>(Kt.rows()), t0 = sys_.torsion_first_free();
  C_t_total_ = sys_.torsion_damping();
  for (int i = 0; i < nt; ++i)
    C_t_total_(i, i) += sys_.params().damping.torsional_viscous_N_m_s *
                        sys_.fe().torsion.node_length_m[t0 + i];
  if (sys_.params().top.mode == TopMode::PI) C_t_total_(0, 0) += sys_.params().top.kp_N_m_s;
  hohl_damping_ = (phi_t_.transpose() * C_t_total_ * phi_t_).diagonal();

  if (opt_.method == StabilityMethod::Modal) {
    const int n = sys_.size(), N = sys_.nodes();
    const int m_t = std::min(opt_.modes, nt);
    const Eigen::MatrixXd Bt = mt.shapes.leftCols(m_t);
    int na = 0, m_a = 0, a0 = 0;
    Modes ma;
    Eigen::MatrixXd Ma;
    if (sys_.has_axial()) {
      a0 = sys_.params().axial.mode == AxialMode::TopVelocity ? 1 : 0;
      na = N - a0;
      Ma = sys_.fe().axial.M.block(a0, a0, na, na);
      ma = modal_analysis(sys_.fe().axial.K.block(a0, a0, na, na), Ma, 0);
    }
    Eigen::MatrixXd Ba;
    if (sys_.has_axial()) {
      m_a = std::min(opt_.modes, na);
      Ba = ma.shapes.leftCols(m_a);
    }
    const int M = sys_.delay_cells();
    const int r = 2 * m_t + 2 * m_a + M;
    R_ = Eigen::MatrixXd::Zero(n, r);
    L_ = Eigen::MatrixXd::Zero(r, n);
    const Eigen::MatrixXd PtM = Bt.transpose() * Mt;
    for (int i = 0; i < nt; ++i) {
      const int ti = sys_.theta_index(t0 + i);
      for (int k = 0; k < m_t; ++k) {
        R_(ti, k) = Bt(i, k);
        R_(ti + 1, m_t + k) = Bt(i, k);
        L_(k, ti) = PtM(k, i);
        L_(m_t + k, ti + 1) = PtM(k, i);
      }
    }
    if (m_a > 0) {
      const Eigen::MatrixXd PaM = Ba.transpose() * Ma;
      const int off = 2 * m_t;
      for (int i = 0; i < na; ++i) {
        const int ai = sys_.axial_index(a0 + i);
        for (int k = 0; k < m_a; ++k) {
          R_(ai, off + k) = Ba(i, k);
          R_(ai + 1, off + m_a + k) = Ba(i, k);
          L_(off + k, ai) = PaM(k, i);
          L_(off + m_a + k, ai + 1) = PaM(k, i);
        }
      }
    }
    for (int c = 0; c < M; ++c) {
      R_(sys_.delay_index(c), 2 * m_t + 2 * m_a + c) = 1.0;
      L_(2 * m_t + 2 * m_a + c, sys_.delay_index(c)) = 1.0;
    }
    uT_r_ = L_ * sys_.unit_bit_torque_response();
    uW_r_ = L_ * sys_.unit_wob_response();
    if (M == 0) {  // linear part independent of the operating point: project once
      Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);
      const Eigen::VectorXd y = sys_.linearisation_state();
      sys_.jacobian_without_bit(y.data(), J);
      Alin_r_ = L_ * J * R_;
      if (opt_.low_rank_update && !sys_.has_axial()) setup_low_rank(Alin_r_, uT_r_, R_);
    }
  } else if (opt_.low_rank_update && !sys_.has_axial()) {
    const int n = sys_.size();
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);
    const Eigen::VectorXd y = sys_.linearisation_state();
    sys_.jacobian_without_bit(y.data(), J);
    setup_low_rank(J, sys_.unit_bit_torque_response(), Eigen::MatrixXd::Identity(n, n));
  }
}

void StabilityAnalyzer::setup_sparse() {
  // The lowest damping_modes torsional modes (incl. the PI spring) for Hohl and the matching,
  // and their modal damping φᵀ C_total φ (C + viscous + k_p at the top) without a dense C.
  const SpMat Kt = sys_.torsion_K_free(), Mt = sys_.torsion_M_free();
  const int want = sys_.options().damping_modes, nt0 = static_cast<int>(Kt.rows());
  const Modes mt = want >= nt0 - 2 ? modal_analysis(Eigen::MatrixXd(Kt), Eigen::MatrixXd(Mt), 0)
                                   : lowest_modes(Kt, Mt, 0, want);
  w_t_ = mt.omega_rad_s;
  phi_t_ = mt.shapes;
  const int nt = static_cast<int>(Kt.rows()), t0 = sys_.torsion_first_free();
  Eigen::VectorXd visc(nt);
  for (int i = 0; i < nt; ++i)
    visc[i] = sys_.params().damping.torsional_viscous_N_m_s * sys_.fe().torsion.node_length_m[t0 + i];
  if (sys_.params().top.mode == TopMode::PI) visc[0] += sys_.params().top.kp_N_m_s;
  hohl_damping_.resize(w_t_.size());
  Eigen::VectorXd Cphi(nt);
  for (int k = 0; k < w_t_.size(); ++k) {
    sys_.apply_torsion_damping(phi_t_.col(k), Cphi);
    hohl_damping_[k] = phi_t_.col(k).dot(Cphi) + phi_t_.col(k).dot(visc.cwiseProduct(phi_t_.col(k)));
  }
  // Low-rank part of the state matrix: acc_i += −m_i⁻¹ Σ_k U_ik c_k U_jk q̇_j per bar.
  const int n = sys_.size();
  auto block = [&](const LowRankDamping& D, const Eigen::VectorXd& minv, int first, bool torsion,
                   Eigen::MatrixXd& P, Eigen::MatrixXd& Q, int col0) {
    for (int i = 0; i < D.U.rows(); ++i) {
      const int r = (torsion ? sys_.theta_index(first + i) : sys_.axial_index(first + i)) + 1;
      for (int k = 0; k < D.rank(); ++k) {
        P(r, col0 + k) = -minv[i] * D.U(i, k) * D.c[k];
        Q(r, col0 + k) = D.U(i, k);
      }
    }
  };
  const LowRankDamping &Dt = sys_.torsion_damping_low_rank(), &Da = sys_.axial_damping_low_rank();
  const int ra = sys_.has_axial() ? Da.rank() : 0;
  sp_P_ = Eigen::MatrixXd::Zero(n, Dt.rank() + ra);
  sp_Q_ = sp_P_;
  block(Dt, sys_.torsion_inverse_mass(), t0, true, sp_P_, sp_Q_, 0);
  if (ra > 0) {
    const int a0 = sys_.params().axial.mode == AxialMode::TopVelocity ? 1 : 0;
    block(Da, sys_.axial_inverse_mass(), a0, false, sp_P_, sp_Q_, Dt.rank());
  }
  sp_omega_top_ = w_t_.size() ? w_t_.maxCoeff() : 0.0;
  if (ra > 0 && Da.omega_rad_s.size()) sp_omega_top_ = std::max(sp_omega_top_, Da.omega_rad_s.maxCoeff());
}

Eigen::VectorXcd StabilityAnalyzer::sparse_eigenvalues() {
  const Eigen::VectorXd y = sys_.linearisation_state();
  std::vector<Eigen::Triplet<double>> t;
  sys_.sparse_jacobian(0.0, y.data(), t);
  const int n = sys_.size();
  SpMat S(n, n);
  S.setFromTriplets(t.begin(), t.end());
  S.makeCompressed();
  LowRankShiftSolve op(S, sp_P_, sp_Q_);
  std::vector<cd> found;
  auto known = [&](cd l) {
    for (const cd& z : found)
      if (std::abs(z - l) <= 1e-8 * std::max(1.0, std::abs(l))) return true;
    return false;
  };
  // A real matrix: eigenvalues come with their conjugates.
  auto search = [&](cd sigma, int want) {
    if (!op.set_shift(sigma)) {
      sigma += cd(1e-7 * std::max(1.0, std::abs(sigma)), 0.0);
      op.set_shift(sigma);
    }
    const ArnoldiResult r = shift_invert_arnoldi(op, sigma, want, 3 * want, 1e-12);
    ++sp_shifts_;
    if (!r.converged) ++sp_unconverged_;
    for (const cd& l : r.lambda)
      for (const cd& z : {l, std::conj(l)})
        if (!known(z)) found.push_back(z);
    return r.radius;
  };
  // The bit-localised real root (λ ≈ −(∂T/∂Ω)/J_bit for a falling torque curve) lies far from
  // the oscillatory modes: its own shift on the real axis.
  const Eigen::VectorXd& minv = sys_.torsion_inverse_mass();
  const double bit_root = -sys_.operating_point().dT_domega_at_wob * minv[minv.size() - 1];
  // Shift-and-invert iteration with the nearest Ritz value as the next shift (Rayleigh-type,
  // Saad §4.3): converges to the real root where its neighbours are far.
  if (bit_root > 0) {
    cd sigma(bit_root, 0.0);
    for (int it = 0; it < 12; ++it) {
      if (!op.set_shift(sigma)) break;
      const ArnoldiResult r = shift_invert_arnoldi(op, sigma, 1, 12, 1e-12);
      ++sp_shifts_;
      if (!r.lambda.empty()) {
        for (const cd& z : {r.lambda.front(), std::conj(r.lambda.front())})
          if (!known(z)) found.push_back(z);
        break;
      }
      if (!(r.nearest.real() > 0)) break;
      sigma = cd(r.nearest.real(), 0.0);
    }
  }
  // Shifts iω up the imaginary axis; each disc of trusted eigenvalues (radius r) overlaps the
  // next (centre moved by 0.9 r), up to 5 % above the highest computed mode.
  const double top = 1.05 * sp_omega_top_;
  double w = 0;
  for (int guard = 0; guard < 100000; ++guard) {
    const double r = search(cd(0.0, w), kSparseEigsPerShift);
    if (w >= top || !std::isfinite(r)) break;
    w = std::min(top, w + std::max(0.9 * r, 1e-6 * std::max(1.0, top)));
  }
  return Eigen::Map<Eigen::VectorXcd>(found.data(), static_cast<Eigen::Index>(found.size()));
}

void StabilityAnalyzer::setup_low_rank(const Eigen::MatrixXd& Alin, const Eigen::VectorXd& u,
                                       const Eigen::MatrixXd& R) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(Alin, true);
  if (es.info() != Eigen::Success) return;
  const Eigen::MatrixXcd V = es.eigenvectors();
  Eigen::PartialPivLU<Eigen::MatrixXcd> lu(V);
  const Eigen::MatrixXcd Vinv = lu.inverse();
  // An ill-conditioned eigenbasis (near-defective A_lin) would make the update inaccurate:
  // keep the dense solve then.
  const double cond = V.cwiseAbs().colwise().sum().maxCoeff() * Vinv.cwiseAbs().colwise().sum().maxCoeff();
  if (!(cond < 1e9)) return;
  lr_lambda_ = es.eigenvalues();
  lr_V_ = R * V;
  lr_Wu_ = Vinv * u;
  lr_Ru_ = R * u;
  lr_trace_lin_ = Alin.trace();
  lr_scale_ = std::max(1.0, lr_lambda_.cwiseAbs().maxCoeff());
  lr_ = true;
}

bool StabilityAnalyzer::low_rank_eigenvalues(Eigen::VectorXcd& ev, const Eigen::VectorXcd* warm,
                                             const Eigen::VectorXcd* warm2) const {
  using cd = std::complex<double>;
  const Eigen::VectorXd y = sys_.linearisation_state();
  const int n = static_cast<int>(lr_lambda_.size());
  // A = A_lin + u sᵀ with s the bit-torque sensitivity row. In the eigenbasis of A_lin the
  // eigenvalues solve the secular equation F(λ) = 1 − Σ_k ρ_k/(λ − λ_k) = 0, with residues
  // ρ_k = (sᵀV)_k (V⁻¹u)_k; tr A = tr A_lin + sᵀu for the check.
  Eigen::RowVectorXcd q = Eigen::RowVectorXcd::Zero(n);
  double tr_su = 0;
  for (const auto& s : sys_.bit_sensitivity(y.data())) {
    q += s.dT * lr_V_.row(s.column);
    tr_su += s.dT * lr_Ru_[s.column];
  }
  Eigen::VectorXcd rho(n);
  for (int k = 0; k < n; ++k) rho[k] = q[k] * lr_Wu_[k];
  const double rmax = rho.cwiseAbs().maxCoeff();
  // Backward check on F itself: |F| small against the size of its terms and the rounding of
  // λ − λ_q (a root within ~ε|λ| of a weakly coupled pole cannot do better).
  std::vector<int> coupled;
  const Eigen::VectorXd abs_rho = rho.cwiseAbs();
  auto backward_ok = [&](cd lam) {
    cd g = 0;
    double S = 1.0, E = 0.0;
    const double eps_lam = 1e-15 * std::abs(lam);
    for (int q2 : coupled) {
      const cd dl = lam - lr_lambda_[q2];
      const double d = std::sqrt(std::norm(dl));
      g += rho[q2] * recip(dl);
      S += abs_rho[q2] / d;
      E += abs_rho[q2] / d * (eps_lam / d);
    }
    return std::abs(1.0 - g) <= 1e-8 * S + 10 * E;
  };
  // The roots are distinct (no two runs met the same root) and Σλ = tr A: m distinct roots of
  // the degree-m polynomial are all of them.
  auto roots_check = [n](const Eigen::VectorXcd& e, double trace) {
    std::vector<cd> c(e.data(), e.data() + n);
    std::sort(c.begin(), c.end(), [](cd x, cd z) { return x.real() < z.real() || (x.real() == z.real() && x.imag() < z.imag()); });
    double sum_abs = 0;
    cd sum = 0;
    for (int i = 0; i < n; ++i) { sum += c[i]; sum_abs += std::abs(c[i]); }
    for (int i = 0; i < n; ++i) {
      const double tol = 1e-9 * std::max(1.0, std::abs(c[i]));
      for (int j = i + 1; j < n && c[j].real() - c[i].real() <= tol; ++j)
        if (std::abs(c[j] - c[i]) <= tol) return false;
    }
    const double tol = 1e-9 * std::max(sum_abs, 1.0);
    return std::abs(sum.real() - trace) <= tol && std::abs(sum.imag()) <= tol;
  };
  // Uncoupled poles (ρ_k = 0: no bit motion in that mode) are eigenvalues of A as they are.
  ev = lr_lambda_;
  for (int k = 0; k < n; ++k)
    if (std::abs(rho[k]) > 1e-14 * std::max(rmax, 1e-300)) coupled.push_back(k);
  // Strongly coupled first: their roots travel far; the weakly coupled ones (roots next to
  // their poles) converge in a few steps whatever has been deflated.
  std::stable_sort(coupled.begin(), coupled.end(),
                   [&](int a, int b) { return std::abs(rho[a]) > std::abs(rho[b]); });
  const int m = static_cast<int>(coupled.size());
  // Starting values: first order λ_k + ρ_k (the Hohl-type estimate) for the weakly coupled;
  // for the most strongly coupled, whose roots can pass neighbouring poles, the eigenvalues of
  // the update restricted to them (a small dense problem: a modal truncation of this one).
  std::vector<cd> start(m);
  for (int a = 0; a < m; ++a) start[a] = lr_lambda_[coupled[a]] + rho[coupled[a]];
  const int nt = warm ? 0 : std::min(m, 24);
  if (nt > 1) {
    Eigen::MatrixXcd D(nt, nt);
    for (int a = 0; a < nt; ++a)
      for (int b = 0; b < nt; ++b)
        D(a, b) = (a == b ? lr_lambda_[coupled[a]] : cd(0)) + lr_Wu_[coupled[a]] * q[coupled[b]];
    Eigen::ComplexEigenSolver<Eigen::MatrixXcd> ces(D, false);
    if (ces.info() == Eigen::Success)
      for (int a = 0; a < nt; ++a) start[a] = ces.eigenvalues()[a];
  }
  // Newton on the deflated characteristic polynomial P(λ) = F(λ) Π_k(λ − λ_k) / Π_j(λ − z_j)
  // over the roots z_j found so far (Maehly), so no run converges onto a root already taken
  // (e.g. both poles of a conjugate pair onto one of the two real roots a strongly excited mode
  // splits into); P grows at infinity, so backtracking on |P| keeps runs bounded.
  //   step = 1 / (F'/F + Σ_k 1/(λ − λ_k) − Σ_j 1/(λ − z_j))
  std::vector<cd> found;
  found.reserve(m);
  // Newton step and (only when backtracking needs it) the merit log|P|; the logs are the
  // expensive part, and the weakly coupled roots converge by plain Newton without them.
  auto newton = [&](cd l, cd& step, bool want_merit) {
    cd g = 0, dg = 0, dlog = 0;
    double lp = 0;
    for (int k : coupled) {
      const cd dl = l - lr_lambda_[k];
      const cd inv = recip(dl);
      g += rho[k] * inv;
      dg -= rho[k] * inv * inv;
      dlog += inv;
      if (want_merit) lp += 0.5 * std::log(std::norm(dl));
    }
    const cd f = 1.0 - g;
    dlog += -dg / f;
    if (want_merit) lp += std::log(std::abs(f));
    for (const cd& z : found) {
      dlog -= recip(l - z);
      if (want_merit) lp -= 0.5 * std::log(std::norm(l - z));
    }
    step = 1.0 / dlog;
    return lp;
  };
  // One root by deflated Newton from `lam` (with backtracking on the merit far out).
  auto deflated = [&](int k, cd lam) {
    if (lam == lr_lambda_[k]) lam += 1e-12 * lr_scale_;
    bool ok = false;
    cd step;
    newton(lam, step, false);
    double m0 = std::numeric_limits<double>::quiet_NaN();  // merit at lam, computed on demand
    for (int it = 0; it < 100 && std::isfinite(std::abs(step)); ++it) {
      const double tol = std::max(1.0, std::abs(lam));
      if (std::abs(step) <= 1e-13 * tol) { lam -= step; ok = true; break; }
      if (std::abs(step) <= 1e-6 * tol) {
        // Close in: plain Newton (quadratic); the merit's rounding noise would stall backtracking.
        lam -= step;
        newton(lam, step, false);
        m0 = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      if (std::isnan(m0)) {
        cd s0;
        m0 = newton(lam, s0, true);
        if (!std::isfinite(m0)) break;
      }
      bool decreased = false;
      double t = 1.0;
      for (int h = 0; h < 40 && !decreased; ++h, t *= 0.5) {
        cd step1;
        const cd l1 = lam - t * step;
        const double m1 = newton(l1, step1, true);
        if (m1 < m0) { lam = l1; step = step1; m0 = m1; decreased = true; }
      }
      if (!decreased) break;
    }
    if (!ok || !std::isfinite(lam.real()) || !std::isfinite(lam.imag())) return false;
    if (!backward_ok(lam)) return false;
    // A real root reached from a complex pole keeps a rounding-level imaginary part.
    if (std::abs(lam.imag()) <= 1e-10 * std::max(1.0, std::abs(lam))) lam.imag(0.0);
    ev[k] = lam;
    found.push_back(lam);
    return true;
  };
  if (warm) {
    // Continuation: each root from the same pole's root at the previous (neighbouring) point,
    // by plain Newton on the characteristic polynomial P(λ) = F(λ) Π_k(λ − λ_k), O(m) a step
    // (no deflation: the starts are near distinct roots; the checks catch two runs meeting one
    // root). Roots where it does not converge quickly (near a collision of two roots) are then
    // found by the deflated Newton over all the others.
    std::vector<int> retry;
    for (int a = 0; a < m; ++a) {
      const int k = coupled[a];
      // Linear predictor from the two previous points when given (equal steps along a line);
      // if Newton does not converge from it, from the previous root itself.
      cd lam;
      bool ok = false;
      for (int trial = warm2 ? 0 : 1; trial < 2 && !ok; ++trial) {
      lam = trial == 0 ? 2.0 * (*warm)[k] - (*warm2)[k] : (*warm)[k];
      if (lam == lr_lambda_[k]) lam += 1e-12 * lr_scale_;
      for (int it = 0; it < 12; ++it) {
        cd g = 0, dg = 0, dlog = 0;
        for (int q2 : coupled) {
          const cd inv = recip(lam - lr_lambda_[q2]);
          g += rho[q2] * inv;
          dg -= rho[q2] * inv * inv;
          dlog += inv;
        }
        dlog += -dg / (1.0 - g);
        const cd step = 1.0 / dlog;
        if (!std::isfinite(step.real()) || !std::isfinite(step.imag())) break;
        lam -= step;
        if (std::norm(step) <= 1e-26 * std::max(1.0, std::norm(lam))) { ok = true; break; }
      }
      ok = ok && backward_ok(lam);
      }
      if (!ok) { retry.push_back(a); continue; }
      if (std::abs(lam.imag()) <= 1e-10 * std::max(1.0, std::abs(lam))) lam.imag(0.0);
      ev[k] = lam;
      found.push_back(lam);
    }
    for (int a : retry)
      if (!deflated(coupled[a], (*warm)[coupled[a]])) return false;
    return roots_check(ev, lr_trace_lin_ + tr_su);
  }
  for (int a = 0; a < m; ++a)
    if (!deflated(coupled[a], start[a])) return false;
  return roots_check(ev, lr_trace_lin_ + tr_su);
}

Eigen::MatrixXd StabilityAnalyzer::state_matrix() const {
  const int n = sys_.size();
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);
  const Eigen::VectorXd y = sys_.linearisation_state();
  sys_.jacobian(0.0, y.data(), J);
  return J;
}

Eigen::MatrixXd StabilityAnalyzer::reduced_state_matrix() const {
  const Eigen::VectorXd y = sys_.linearisation_state();
  Eigen::MatrixXd A;
  if (Alin_r_.size() > 0) {
    A = Alin_r_;
  } else {
    const int n = sys_.size();
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);
    sys_.jacobian_without_bit(y.data(), J);
    A = L_ * J * R_;
  }
  // Bit terms: acc += u_T (−… folded in u) · Σ_c ∂TOB/∂y_c y_c, likewise WOB.
  Eigen::RowVectorXd rowT = Eigen::RowVectorXd::Zero(A.cols()), rowW = rowT;
  for (const auto& s : sys_.bit_sensitivity(y.data())) {
    rowT += s.dT * R_.row(s.column);
    rowW += s.dW * R_.row(s.column);
  }
  A.noalias() += uT_r_ * rowT;
  if (sys_.has_axial()) A.noalias() += uW_r_ * rowW;
  return A;
}

StabilityPoint StabilityAnalyzer::at(double rpm, double wob_N) { return solve(rpm, wob_N, false); }
StabilityPoint StabilityAnalyzer::next(double rpm, double wob_N) { return solve(rpm, wob_N, true); }

StabilityPoint StabilityAnalyzer::solve(double rpm, double wob_N, bool continuation) {
  sys_.set_operating_point(rpm, wob_N, sys_.params().axial.top_velocity_m_s);
  const OperatingPoint& op = sys_.operating_point();
  StabilityPoint P;
  P.rpm = rpm;
  P.wob_N = op.wob_N;
  P.tob_N_m = op.tob_N_m;
  P.doc_m = op.doc_m;
  P.torque_slope = op.dT_domega_at_wob;

  Eigen::VectorXcd ev;
  bool done = false;
  if (sys_.sparse()) {
    ev = sparse_eigenvalues();
    done = true;
  } else if (lr_) {
    // The predictor needs the two previous points on this line, equally spaced (a map row).
    const bool two = continuation && lr_warm_valid_ >= 2 &&
                     std::abs((rpm - lr_prev_rpm_) - (lr_prev_rpm_ - lr_prev2_rpm_)) <= 1e-9 * std::max(1.0, std::abs(rpm)) &&
                     wob_N == lr_prev_wob_ && wob_N == lr_prev2_wob_;
    bool continued = false;
    if (continuation && lr_warm_valid_ >= 1) {
      continued = done = low_rank_eigenvalues(ev, &lr_prev_, two ? &lr_prev2_ : nullptr);
      (done ? lr_cont_points_ : lr_cont_failures_)++;
    }
    if (!done) done = low_rank_eigenvalues(ev, nullptr, nullptr);
    (done ? lr_points_ : lr_fallbacks_)++;
    if (done) {
      lr_prev2_ = std::move(lr_prev_);
      lr_prev_ = ev;
      lr_prev2_rpm_ = lr_prev_rpm_; lr_prev2_wob_ = lr_prev_wob_;
      lr_prev_rpm_ = rpm; lr_prev_wob_ = wob_N;
      // A point solved afresh pairs roots with poles in its own way: no predictor across it.
      lr_warm_valid_ = continued ? std::min(2, lr_warm_valid_ + 1) : 1;
    } else {
      lr_warm_valid_ = 0;
    }
  }
  if (!done) {
    const Eigen::MatrixXd A = opt_.method == StabilityMethod::Full ? state_matrix() : reduced_state_matrix();
    Eigen::EigenSolver<Eigen::MatrixXd> es(A, /*computeEigenvectors=*/false);
    ev = es.eigenvalues();
  }
  const double scale = std::max(1.0, ev.cwiseAbs().maxCoeff());
  std::vector<std::complex<double>> up;
  for (int i = 0; i < ev.size(); ++i)
    if (ev[i].imag() >= 0 && std::abs(ev[i]) > 1e-10 * scale) up.push_back(ev[i]);
  std::sort(up.begin(), up.end(), [](auto a, auto b) { return a.imag() < b.imag(); });
  P.eigenvalues = Eigen::Map<Eigen::VectorXcd>(up.data(), static_cast<Eigen::Index>(up.size()));
  P.max_growth_rate = -std::numeric_limits<double>::infinity();
  for (const auto& l : up)
    if (l.real() > P.max_growth_rate) {
      P.max_growth_rate = l.real();
      P.max_growth_frequency_Hz = l.imag() / (2 * M_PI);
    }
  P.stable = P.max_growth_rate < 0;

  // Hohl criterion over every torsional mode (O(n): the modal damping is precomputed).
  const int nmodes = static_cast<int>(w_t_.size());
  const int last = static_cast<int>(phi_t_.rows()) - 1;
  int highest_unstable = -1;
  P.hohl_max_growth_rate = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < nmodes; ++k) {
    const double b = phi_t_(last, k);
    const double g = 0.5 * (-P.torque_slope * b * b - hohl_damping_[k]);
    P.hohl_max_growth_rate = std::max(P.hohl_max_growth_rate, g);
    if (g > 0) highest_unstable = k;
  }
  P.hohl_stable = highest_unstable < 0;
  // Unstable eigenvalues: the mode nearest in frequency.
  for (const auto& l : up) {
    if (l.real() < 0) continue;
    const double* w0 = w_t_.data();
    const double* it = std::lower_bound(w0, w0 + nmodes, l.imag());
    int k = static_cast<int>(it - w0);
    if (k >= nmodes || (k > 0 && l.imag() - w0[k - 1] < w0[k] - l.imag())) --k;
    highest_unstable = std::max(highest_unstable, std::max(k, 0));
  }
  const int nm = report_modes_ > 0 ? std::min(report_modes_, nmodes)
                                   : std::min(nmodes, std::max(kAutoReportModes, highest_unstable + 1));

  // Per reported torsional mode: Hohl criterion and the eigenvalue nearest to −Dω + iω√(1−D²).
  for (int k = 0; k < nm; ++k) {
    ModeStability m;
    const double w = w_t_[k];
    m.frequency_Hz = w / (2 * M_PI);
    m.bit_amplitude = phi_t_(last, k);
    const double c = hohl_damping_[k];
    m.damping_ratio = w > 0 ? c / (2 * w) : 0.0;
    m.hohl_excitation = -P.torque_slope * m.bit_amplitude * m.bit_amplitude;
    m.hohl_damping = c;
    m.hohl_unstable = m.hohl_excitation > m.hohl_damping;
    m.hohl_growth_rate = 0.5 * (m.hohl_excitation - m.hohl_damping);
    const double D = std::min(0.99, m.damping_ratio);
    const std::complex<double> guess(m.hohl_growth_rate, w * std::sqrt(1 - D * D));
    double best = std::numeric_limits<double>::infinity();
    for (const auto& l : up)
      if (std::abs(l - guess) < best) {
        best = std::abs(l - guess);
        m.growth_rate = l.real();
        m.eig_frequency_Hz = l.imag() / (2 * M_PI);
      }
    P.modes.push_back(m);
  }
  return P;
}

}  // namespace drillsim::ds
