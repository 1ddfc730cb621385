#include "drillsim/drillstring/stability.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace drillsim::ds {


StabilityAnalyzer::StabilityAnalyzer(const DrillStringSystem& sys, const StabilityOptions& opt,
                                     int report_modes)
    : sys_(sys), opt_(opt), report_modes_(report_modes) {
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
    }
  }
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

StabilityPoint StabilityAnalyzer::at(double rpm, double wob_N) {
  sys_.set_operating_point(rpm, wob_N, sys_.params().axial.top_velocity_m_s);
  const OperatingPoint& op = sys_.operating_point();
  StabilityPoint P;
  P.rpm = rpm;
  P.wob_N = op.wob_N;
  P.tob_N_m = op.tob_N_m;
  P.doc_m = op.doc_m;
  P.torque_slope = op.dT_domega_at_wob;

  const Eigen::MatrixXd A = opt_.method == StabilityMethod::Full ? state_matrix() : reduced_state_matrix();
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, /*computeEigenvectors=*/false);
  const Eigen::VectorXcd ev = es.eigenvalues();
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

  // Per torsional mode: Hohl criterion and the eigenvalue nearest to −Dω + iω√(1−D²).
  const int nm = std::min<int>(report_modes_, static_cast<int>(w_t_.size()));
  const int last = static_cast<int>(phi_t_.rows()) - 1;
  for (int k = 0; k < nm; ++k) {
    ModeStability m;
    const double w = w_t_[k];
    m.frequency_Hz = w / (2 * M_PI);
    m.bit_amplitude = phi_t_(last, k);
    const double c = phi_t_.col(k).dot(C_t_total_ * phi_t_.col(k));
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
