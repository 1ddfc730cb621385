#include "drillsim/coupling/window_stats.hpp"

#include "drillsim/util/text.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

namespace drillsim::coupling {

Eigen::MatrixXd area_weights(const Eigen::VectorXd& rpm, const Eigen::VectorXd& wob) {
  auto weights = [](const Eigen::VectorXd& x) {
    Eigen::VectorXd w = Eigen::VectorXd::Zero(x.size());
    for (long k = 0; k + 1 < x.size(); ++k) {
      w[k] += 0.5 * (x[k + 1] - x[k]);
      w[k + 1] += 0.5 * (x[k + 1] - x[k]);
    }
    return w;
  };
  return weights(wob) * weights(rpm).transpose();
}

double stable_area(const Eigen::MatrixXd& G, const Eigen::VectorXd& rpm, const Eigen::VectorXd& wob) {
  const Eigen::MatrixXd w = area_weights(rpm, wob);
  double A = 0;
  for (long k = 0; k < G.size(); ++k)
    if (G(k) < 0) A += w(k);
  return A;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double x = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(x);
  return i + 1 < v.size() ? v[i] + (x - static_cast<double>(i)) * (v[i + 1] - v[i]) : v.back();
}

std::vector<double> variance_shares(const Sensitivity& s, const std::vector<double>& rho) {
  std::vector<double> share(s.ft.size());
  const double var = variance(s, rho);
  for (std::size_t k = 0; k < share.size(); ++k) {
    Sensitivity one = s;
    for (std::size_t q = 0; q < share.size(); ++q)
      if (q != k) one.ft[q] = one.fn[q] = 0.0;
    share[k] = var > 0 ? variance(one, rho) / var : 0.0;
  }
  return share;
}

BoundaryError boundary_error(const std::vector<std::vector<double>>& crossings,
                             const std::vector<std::vector<double>>& reference) {
  BoundaryError e;
  double sum = 0;
  long n = 0;
  for (std::size_t b = 0; b < reference.size(); ++b) {
    if (crossings[b].size() != reference[b].size()) {
      e.matched = false;
      continue;
    }
    for (std::size_t q = 0; q < reference[b].size(); ++q) {
      const double d = std::abs(crossings[b][q] - reference[b][q]);
      e.max_rpm = std::max(e.max_rpm, d);
      sum += d;
      ++n;
    }
  }
  e.mean_rpm = n ? sum / static_cast<double>(n) : 0.0;
  if (!e.matched) e.max_rpm = std::numeric_limits<double>::infinity();
  return e;
}

WindowDraws window_draws(const std::vector<WindowUnderErrors>& bits, const Eigen::MatrixXd& weights, int draws,
                         std::uint64_t seed) {
  const std::size_t nb = bits.size();
  WindowDraws D;
  D.stable_area.resize(nb);
  D.point_slope.resize(nb);
  for (int r = 0; r < draws && nb > 0; ++r) {
    std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> z;  // per map: (z_t, z_n)
    for (const WindowUnderErrors& R : bits) {
      if (!R.data || z.count(R.map_key)) continue;
      const ForceMapData q = map_realisation(*R.data, util::fnv1a64(R.map_key) + seed * 1000003u + static_cast<std::uint64_t>(r));
      std::vector<double> zt(q.size(), 0.0), zn(q.size(), 0.0);
      for (std::size_t k = 0; k < q.size(); ++k) {
        if (R.data->ft_se_N_m[k] > 0) zt[k] = (q.ft_N_m[k] - R.data->ft_N_m[k]) / R.data->ft_se_N_m[k];
        if (R.data->fn_se_N_m[k] > 0) zn[k] = (q.fn_N_m[k] - R.data->fn_N_m[k]) / R.data->fn_se_N_m[k];
      }
      z[R.map_key] = {std::move(zt), std::move(zn)};
    }
    for (std::size_t b = 0; b < nb; ++b) {
      const WindowUnderErrors& R = bits[b];
      auto shift = [&](const Sensitivity& a) {
        if (!R.data) return 0.0;
        const auto& [zt, zn] = z.at(R.map_key);
        double x = 0;
        for (std::size_t k = 0; k < zt.size(); ++k) x += a.ft[k] * zt[k] + a.fn[k] * zn[k];
        return x;
      };
      double A = 0;
      for (long k = 0; k < R.growth.size(); ++k) {
        bool stable;
        if (!R.data) stable = R.growth(k) < 0;
        else if (std::isnan(R.critical_shift(k))) stable = R.p_unstable(k) < 0.5;
        else stable = !(shift(R.sensitivities[static_cast<std::size_t>(k)]) <= R.critical_shift(k));
        A += stable ? weights(k) : 0.0;
      }
      D.stable_area[b].push_back(A);
      D.point_slope[b].push_back(R.point_slope + shift(R.point_sensitivity));
    }
  }
  return D;
}

}  // namespace drillsim::coupling
