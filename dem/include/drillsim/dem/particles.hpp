#pragma once
// Struct-of-arrays particle state of the 2D model (disks of depth t = 1 m).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace drillsim::dem {

/// Per-particle flags.
enum ParticleFlag : std::uint8_t {
  kFixed = 1,        ///< kinematic: moves with its set velocity, forces ignored
  kFixRotation = 2,  ///< translation free, rotation held at its set angular velocity
};

/// Disk state. mass = ρπR²t, inertia = ½ m R² (solid disk about its axis).
/// fx, fy, torque hold the total force and moment of the last force evaluation; with rolling
/// sub-steps (SimulationParams::rolling_substeps) torque leaves out the rolling moments, which
/// change within a step.
struct Particles {
  std::vector<double> x, y;          ///< centre [m]
  std::vector<double> vx, vy;        ///< velocity [m/s]
  std::vector<double> theta, omega;  ///< rotation [rad], angular velocity [rad/s] (counter-clockwise)
  std::vector<double> radius;        ///< [m]
  std::vector<double> density;       ///< [kg/m³]
  std::vector<double> mass;          ///< [kg]
  std::vector<double> inertia;       ///< [kg·m²]
  std::vector<double> fx, fy;        ///< total force [N]
  std::vector<double> torque;        ///< total moment [N·m]
  std::vector<double> ext_fx, ext_fy, ext_torque;  ///< user-applied loads, held until changed
  std::vector<std::uint8_t> flags;   ///< ParticleFlag bits
  std::vector<int> group;            ///< free label for scenes (e.g. specimen, chip, platen)

  std::size_t size() const { return x.size(); }
};

}  // namespace drillsim::dem
