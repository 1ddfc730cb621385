#pragma once
// A complete, reusable particle assembly: particles, bonds with their state and the contact
// history. Plain data, so scenes can store it (HDF5 in the app layer) and load it again with
// Simulation::add_specimen.
#include "drillsim/dem/laws.hpp"

#include <cstdint>
#include <vector>

namespace drillsim::dem {

struct Specimen {
  std::vector<double> x, y, radius, theta, density;  ///< [m], [m], [m], [rad], [kg/m³]
  std::vector<double> vx, vy, omega;                 ///< [m/s], [rad/s] (empty = at rest)
  std::vector<std::uint8_t> flags;
  std::vector<int> group;

  struct Bond {
    std::uint32_t i = 0, j = 0;
    double sigma_c_Pa = 0.0, tau_c_Pa = 0.0;  ///< drawn strengths
    BondState state;                          ///< current forces (reference state = install)
    bool intact = true;
  };
  std::vector<Bond> bonds;

  /// Particle-contact history (tangential spring, δ_max, rolling moment), for a seamless restart.
  struct ContactHistory {
    std::uint32_t i = 0, j = 0;
    double fs_N = 0.0, delta_max_m = 0.0, moment_N_m = 0.0;
  };
  std::vector<ContactHistory> contacts;

  std::size_t size() const { return x.size(); }
};

/// The specimen without the particles with drop[i] != 0 (drop.size() == s.size()); their bonds
/// and contact history go too, the others are renumbered in order.
Specimen specimen_subset(const Specimen& s, const std::vector<std::uint8_t>& drop);

}  // namespace drillsim::dem
