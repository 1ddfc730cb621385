#include "drillsim/coupling/force_map.hpp"

#include "drillsim/util/text.hpp"

#include <cstdio>

namespace drillsim::coupling {

using util::num;

namespace {

void check_axis(const std::vector<double>& x, const std::string& name, std::size_t min_nodes) {
  if (x.size() < min_nodes)
    throw std::invalid_argument("axis '" + name + "' has " + std::to_string(x.size()) + " node(s); needs at least " +
                                std::to_string(min_nodes));
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) throw std::invalid_argument("axis '" + name + "' node " + std::to_string(i) + " is not finite");
    if (x[i] < 0)
      throw std::invalid_argument("axis '" + name + "' node " + std::to_string(i) + " = " + num(x[i]) + " is negative");
    if (i > 0 && !(x[i] > x[i - 1]))
      throw std::invalid_argument("axis '" + name + "' is not strictly increasing at node " + std::to_string(i) + " (" +
                                  num(x[i - 1]) + ", " + num(x[i]) + ")");
  }
}

EdgeMode edge(Extrapolation e) { return e == Extrapolation::Linear ? EdgeMode::Linear : EdgeMode::Clamp; }

}  // namespace

std::string to_string(Extrapolation e) {
  switch (e) {
    case Extrapolation::Error: return "error";
    case Extrapolation::Clamp: return "clamp";
    case Extrapolation::Linear: return "linear";
    case Extrapolation::Origin: return "origin";
  }
  return "?";
}

Extrapolation extrapolation_from_string(const std::string& s) {
  if (s == "error") return Extrapolation::Error;
  if (s == "clamp") return Extrapolation::Clamp;
  if (s == "linear") return Extrapolation::Linear;
  if (s == "origin") return Extrapolation::Origin;
  throw std::invalid_argument("unknown extrapolation '" + s + "' (allowed: error, clamp, linear, origin)");
}

void validate(const ForceMapData& m) {
  check_axis(m.speed_m_s, "speed_m_s", 2);
  check_axis(m.doc_m, "doc_m", 2);
  if (m.wear_m.size() > 1) check_axis(m.wear_m, "wear_m", 2);
  if (m.wear_m.size() == 1 && !(m.wear_m[0] >= 0)) throw std::invalid_argument("axis 'wear_m' node 0 is negative");
  const std::size_t n = m.size();
  auto check_values = [&](const std::vector<double>& v, const std::string& name, bool se) {
    if (v.size() != n)
      throw std::invalid_argument("'" + name + "' has " + std::to_string(v.size()) + " values; the axes need " +
                                  std::to_string(n));
    for (std::size_t i = 0; i < n; ++i)
      if (!std::isfinite(v[i]) || (se && v[i] < 0))
        throw std::invalid_argument("'" + name + "' value " + std::to_string(i) + " = " + num(v[i]) +
                                    (se ? " is not a finite standard error >= 0" : " is not finite"));
  };
  check_values(m.ft_N_m, "ft_N_m", false);
  check_values(m.fn_N_m, "fn_N_m", false);
  check_values(m.ft_se_N_m, "ft_se_N_m", true);
  check_values(m.fn_se_N_m, "fn_se_N_m", true);
  if (!m.ft_fn_corr.empty()) {
    check_values(m.ft_fn_corr, "ft_fn_corr", false);
    for (std::size_t i = 0; i < n; ++i)
      if (!(std::abs(m.ft_fn_corr[i]) <= 1))
        throw std::invalid_argument("'ft_fn_corr' value " + std::to_string(i) + " = " + num(m.ft_fn_corr[i]) +
                                    " is not a correlation in [-1, 1]");
  }
}

bool ForceMapData::has_errors() const {
  for (const auto* v : {&ft_se_N_m, &fn_se_N_m})
    for (double x : *v)
      if (x > 0) return true;
  return false;
}

Range ForceMap::wear_data_range() const {
  if (wear_axis_) return {data_.wear_m.front(), data_.wear_m.back()};
  return {data_.provenance.wear_flat_m, data_.provenance.wear_flat_m};
}

ForceMap::ForceMap(ForceMapData data, MapOptions opt) : data_(std::move(data)), opt_(std::move(opt)) {
  validate(data_);
  if (opt_.speed.low == Extrapolation::Origin || opt_.speed.high == Extrapolation::Origin ||
      opt_.wear.low == Extrapolation::Origin || opt_.wear.high == Extrapolation::Origin ||
      opt_.doc.high == Extrapolation::Origin)
    throw std::invalid_argument("extrapolation 'origin' applies to the low end of the depth of cut only");
  wear_axis_ = data_.wear_m.size() > 1;
  const std::size_t nv = data_.speed_m_s.size(), nd = data_.doc_m.size(), nw = std::max<std::size_t>(1, data_.wear_m.size());
  // Origin: prepend d = 0 with zero force (and zero standard error) unless the grid has it.
  const bool add0 = opt_.doc.low == Extrapolation::Origin && data_.doc_m.front() > 0;
  doc_nodes_ = data_.doc_m;
  if (add0) doc_nodes_.insert(doc_nodes_.begin(), 0.0);
  const std::size_t nd2 = doc_nodes_.size();
  // The origin node: a sharp cutter carries no force without a cut (F = 0 at d = 0); a worn one
  // still presses its wear flat on the rock, F(0) = σℓ (and μσℓ tangentially) in the
  // cutting–friction split of Detournay & Defourny (1992), docs/COUPLING.md: there F(0) is
  // the intercept of the line through the two shallowest nodes (the friction part does not
  // depend on d, the cutting part is proportional to it), not below 0, with the shallowest
  // node's standard error.
  auto wear_of = [&](std::size_t k) { return wear_axis_ ? data_.wear_m[k] : data_.provenance.wear_flat_m; };
  auto grid = [&](const std::vector<double>& v, bool se) {
    std::vector<double> g(nv * nd2 * nw, 0.0);
    for (std::size_t i = 0; i < nv; ++i)
      for (std::size_t k = 0; k < nw; ++k) {
        for (std::size_t j = 0; j < nd; ++j) g[(i * nd2 + j + (add0 ? 1 : 0)) * nw + k] = v[data_.index(i, j, k)];
        if (!add0 || !(wear_of(k) > 0)) continue;
        const double f1 = v[data_.index(i, 0, k)], f2 = v[data_.index(i, 1, k)];
        const double d1 = data_.doc_m[0], d2 = data_.doc_m[1];
        g[(i * nd2) * nw + k] = se ? f1 : std::max(0.0, f1 - d1 * (f2 - f1) / (d2 - d1));
      }
    return g;
  };
  std::vector<std::vector<double>> axes{data_.speed_m_s, doc_nodes_};
  if (wear_axis_) axes.push_back(data_.wear_m);
  forces_ = TensorHermite(axes, {grid(data_.ft_N_m, false), grid(data_.fn_N_m, false)}, opt_.slopes);
  se_ = TensorHermite(axes, {grid(data_.ft_se_N_m, true), grid(data_.fn_se_N_m, true)}, SlopeRule::FiniteDifference);
}

CutterForces ForceMap::at(double v, double d, double w, bool with_se) const {
  auto check = [&](double x, const std::vector<double>& nodes, const AxisExtrapolation& e, const char* what,
                   const char* unit, const char* axis) {
    const bool below = x < nodes.front() && e.low == Extrapolation::Error;
    const bool above = x > nodes.back() && e.high == Extrapolation::Error;
    if (!(below || above) && std::isfinite(x)) return;
    std::string msg = opt_.label + ": " + what + " " + num(x) + " " + unit + " at (v = " + num(v) +
                      " m/s, d = " + num(d) + " m" + (wear_axis_ ? ", wear flat = " + num(w) + " m" : std::string()) +
                      ") is outside the map's range [" + num(nodes.front()) + ", " + num(nodes.back()) + "] " + unit;
    msg += std::isfinite(x) ? std::string(" and no extrapolation was chosen for its ") + (below ? "low" : "high") + " end"
                            : std::string(" (not a finite number)");
    throw MapRangeError(msg, axis, x, nodes.front(), nodes.back());
  };
  check(v, data_.speed_m_s, opt_.speed, "cutting speed", "m/s", "speed_m_s");
  check(d, doc_nodes_, opt_.doc, "depth of cut", "m", "doc_m");  // Origin: nodes start at 0
  if (wear_axis_) check(w, data_.wear_m, opt_.wear, "wear flat", "m", "wear_m");
  if (opt_.doc.low == Extrapolation::Origin && d < 0)
    throw MapRangeError(opt_.label + ": depth of cut " + num(d) + " m is negative", "doc_m", d, 0.0, doc_nodes_.back());

  const double x[3] = {v, d, w};
  const EdgeMode lo[3] = {edge(opt_.speed.low), edge(opt_.doc.low), edge(opt_.wear.low)};
  const EdgeMode hi[3] = {edge(opt_.speed.high), edge(opt_.doc.high), edge(opt_.wear.high)};
  double f[2], g[6] = {0, 0, 0, 0, 0, 0};
  forces_.eval_all(x, lo, hi, f, g);
  const int k = forces_.dims();
  CutterForces F;
  F.ft_N_m = f[0];
  F.dft_dv = g[0];
  F.dft_dd = g[1];
  F.fn_N_m = f[1];
  F.dfn_dv = g[k];
  F.dfn_dd = g[k + 1];
  if (with_se) {
    F.ft_se_N_m = se_.eval_linear(x, 0);
    F.fn_se_N_m = se_.eval_linear(x, 1);
  }
  return F;
}

Range ForceMap::speed_range() const {
  constexpr double inf = std::numeric_limits<double>::infinity();
  return {opt_.speed.low == Extrapolation::Error ? data_.speed_m_s.front() : 0.0,
          opt_.speed.high == Extrapolation::Error ? data_.speed_m_s.back() : inf};
}

Range ForceMap::doc_range() const {
  constexpr double inf = std::numeric_limits<double>::infinity();
  return {opt_.doc.low == Extrapolation::Error ? doc_nodes_.front() : 0.0,
          opt_.doc.high == Extrapolation::Error ? doc_nodes_.back() : inf};
}

double ForceMap::static_speed_m_s() const {
  return opt_.speed.low == Extrapolation::Error ? data_.speed_m_s.front() : 0.0;
}

std::string ForceMap::describe() const {
  std::string s = opt_.label + ": " + std::to_string(data_.speed_m_s.size()) + " speeds [" + num(data_.speed_m_s.front()) +
                  ", " + num(data_.speed_m_s.back()) + "] m/s x " + std::to_string(data_.doc_m.size()) + " depths [" +
                  num(data_.doc_m.front()) + ", " + num(data_.doc_m.back()) + "] m";
  if (wear_axis_)
    s += " x " + std::to_string(data_.wear_m.size()) + " wear flats [" + num(data_.wear_m.front()) + ", " +
         num(data_.wear_m.back()) + "] m";
  else
    s += ", wear flat " + num(data_.provenance.wear_flat_m) + " m";
  s += std::string("; slopes ") + (opt_.slopes == SlopeRule::Monotone ? "monotone" : "finite-difference") +
       "; extrapolation speed " + to_string(opt_.speed.low) + "/" + to_string(opt_.speed.high) + ", depth " +
       to_string(opt_.doc.low) + "/" + to_string(opt_.doc.high);
  if (wear_axis_) s += ", wear " + to_string(opt_.wear.low) + "/" + to_string(opt_.wear.high);
  return s;
}

}  // namespace drillsim::coupling
