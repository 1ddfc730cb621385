#pragma once
// ParaView snapshots of a DEM run: particle states in one HDF5 file per scene run
// (NAME_<scene>_snapshots.h5) and one XDMF 3 time series per test (NAME_<scene>_<test>.xmf)
// that references it. Each time step is a spatial collection of
//   particles: Polyvertex cells with radius, velocity, angular_velocity, broken_bonds,
//              Love–Weber stress (tensor, compression negative) and mean_stress;
//   bonds (optional): Polyline cells of 2 nodes with bond_state 0 intact, 1 broken in
//              tension, 2 broken in shear;
//   outlines (optional, e.g. the cutter): one Polygon (closed mesh wall) or Polyline cell
//              through the wall's vertices at the snapshot time, in a grid of its own name.
// The .xmf is rewritten (atomically) after every snapshot, so an interrupted run leaves a file
// ParaView opens with every snapshot written so far. When the grains or bonds change (the
// steady-state cutting domain removes and adds grains), every later snapshot carries its own
// radius, cells, persistent particle ids and bond connectivity.
#include "drillsim/h5/h5.hpp"
#include "drillsim/dem/dem.hpp"

#include <string>
#include <vector>

namespace drillsim::app {

class SnapshotWriter {
 public:
  /// Creates (truncates) h5_path; xmf files go beside it.
  SnapshotWriter(std::string h5_path, bool bonds);
  /// Draw mesh wall `wall` of the simulation (e.g. the cutter) as the grid `name` in every
  /// snapshot of the tests begun after this call: its vertices where the wall is at the time of
  /// the snapshot, as one polygon (closed) or one polyline.
  void add_outline(const std::string& name, std::size_t wall, bool closed);
  /// Start the time series of one test: its .xmf path and title. Writes the constant data
  /// (radius, bond connectivity) of the simulation as it is now.
  void begin_test(const std::string& test, const std::string& xmf_path, const dem::Simulation& sim);
  /// One snapshot of the current state (step counted from the test start).
  void write(const dem::Simulation& sim, double porosity, long step);
  std::size_t snapshots() const { return steps_.size(); }
  const std::string& h5_path() const { return h5_path_; }
  const std::vector<std::string>& xmf_paths() const { return xmf_paths_; }

 private:
  void write_xmf() const;
  std::string h5_path_;
  bool bonds_;
  h5::Handle file_;
  std::string test_, xmf_;
  std::size_t n_ = 0, nb_ = 0;
  bool variable_ = false;  ///< the domain changed: topology written per step from then on
  struct Step {
    std::string group;
    double time_s;
    std::size_t n, nb;
    bool own;  ///< radius, cells and bonds in the step's group (else the test's)
  };
  std::vector<Step> steps_;
  struct Outline {
    std::string name;
    std::size_t wall;
    bool closed;
    std::size_t vertices = 0;  ///< of the wall at begin_test
  };
  std::vector<Outline> outlines_;  ///< added so far
  std::vector<Outline> drawn_;     ///< those of the current test (added before it began)
  std::vector<std::string> xmf_paths_;
};

/// Bond states for the snapshots: 0 intact, 1 broken in tension, 2 broken in shear.
std::vector<std::int32_t> bond_states(const dem::Simulation& sim);

}  // namespace drillsim::app
