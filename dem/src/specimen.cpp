// Specimen helpers (specimen.hpp).
#include "drillsim/dem/specimen.hpp"

#include "drillsim/dem/error.hpp"

namespace drillsim::dem {

Specimen specimen_subset(const Specimen& s, const std::vector<std::uint8_t>& drop) {
  if (drop.size() != s.size())
    throw ParameterError("specimen_subset mask size", static_cast<double>(drop.size()), "= " + std::to_string(s.size()));
  Specimen o;
  std::vector<std::uint32_t> map(s.size(), 0xFFFFFFFFu);
  std::uint32_t n = 0;
  auto opt = [&](const auto& v, auto& out, std::size_t i) {
    if (!v.empty()) out.push_back(v[i]);
  };
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (drop[i]) continue;
    map[i] = n++;
    o.x.push_back(s.x[i]);
    o.y.push_back(s.y[i]);
    o.radius.push_back(s.radius[i]);
    o.density.push_back(s.density[i]);
    opt(s.theta, o.theta, i);
    opt(s.vx, o.vx, i);
    opt(s.vy, o.vy, i);
    opt(s.omega, o.omega, i);
    opt(s.flags, o.flags, i);
    opt(s.group, o.group, i);
  }
  for (Specimen::Bond b : s.bonds) {
    if (drop[b.i] || drop[b.j]) continue;
    b.i = map[b.i];
    b.j = map[b.j];
    o.bonds.push_back(b);
  }
  for (Specimen::ContactHistory h : s.contacts) {
    if (drop[h.i] || drop[h.j]) continue;
    h.i = map[h.i];
    h.j = map[h.j];
    o.contacts.push_back(h);
  }
  return o;
}

}  // namespace drillsim::dem
