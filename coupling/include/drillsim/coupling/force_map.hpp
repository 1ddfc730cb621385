#pragma once
// Cutter forces per unit length: the interface the bit summation uses (CutterForceModel), and
// the DEM-made force map that implements it by C¹ interpolation (ForceMap).
//
// A map is a grid over cutting speed v [m/s] × depth of cut d [m] (× wear-flat length ℓ [m]
// when it has a wear axis) of steady-state forces on one cutter per unit out-of-plane length
// (the DEM's t = 1 m): Ft tangential (resisting the cut) and Fn normal (pushing the cutter out
// of the rock), both in N/m, with their standard errors. One map holds one rock / rate model;
// other rate models are other maps.
#include "drillsim/coupling/hermite.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace drillsim::coupling {

/// Forces on one cutter per unit length at (v, d, ℓ) and their partial derivatives.
struct CutterForces {
  double ft_N_m = 0, fn_N_m = 0;
  double dft_dv = 0, dft_dd = 0;  ///< [N·s/m²], [N/m²]
  double dfn_dv = 0, dfn_dd = 0;
  double ft_se_N_m = 0, fn_se_N_m = 0;  ///< standard errors (0 for exact laws)
};

/// Where a cutter-force model is defined (per end: a finite bound, or ±inf when the model or
/// its chosen extrapolation covers everything beyond).
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool contains(double x) const { return x >= lo && x <= hi; }
};

class CutterForceModel {
 public:
  virtual ~CutterForceModel() = default;
  /// Forces at speed v ≥ 0, depth of cut d > 0, wear flat ℓ ≥ 0 (standard errors only when
  /// with_se). Throws MapRangeError outside the model's range.
  virtual CutterForces at(double v_m_s, double doc_m, double wear_m, bool with_se = true) const = 0;
  virtual Range speed_range() const { return {0.0, std::numeric_limits<double>::infinity()}; }
  virtual Range doc_range() const { return {0.0, std::numeric_limits<double>::infinity()}; }
  /// Where the model has data (a map's nodes); beyond it its values are extrapolated. The
  /// coverage report of the bit law counts the cutters outside these.
  virtual Range speed_data_range() const { return speed_range(); }
  virtual Range doc_data_range() const { return doc_range(); }
  virtual Range wear_data_range() const { return {0.0, std::numeric_limits<double>::infinity()}; }
  /// The speed the bit's static torque is taken at (Ω → 0): 0 where the model or its low-speed
  /// extrapolation reaches v = 0, else the lowest speed it has.
  virtual double static_speed_m_s() const { return 0.0; }
  /// Whether the model resolves wear-flat length; if not, wear_for_all() is the only ℓ it knows.
  virtual bool has_wear_axis() const { return true; }
  virtual double wear_for_all_m() const { return 0.0; }
  virtual std::string describe() const = 0;
};

/// A point outside the map's range on an axis without extrapolation. Derives from
/// std::invalid_argument so that the app reports it as bad input during validation.
class MapRangeError : public std::invalid_argument {
 public:
  MapRangeError(const std::string& msg, std::string axis, double value, double lo, double hi)
      : std::invalid_argument(msg), axis_(std::move(axis)), value_(value), lo_(lo), hi_(hi) {}
  const std::string& axis() const { return axis_; }
  double value() const { return value_; }
  double lo() const { return lo_; }
  double hi() const { return hi_; }

 private:
  std::string axis_;
  double value_, lo_, hi_;
};

/// What the map does beyond one end of an axis.
///  Error:  refuse (MapRangeError naming the point and the range) — the default.
///  Clamp:  the edge value; derivative zero outside (C⁰ at the edge).
///  Linear: edge value + edge slope × distance (C¹ at the edge).
///  Origin: depth-of-cut axis, low end only: the grid gets the node d = 0, so 0 < d < d_min is
///          interpolated C¹ towards it; d ≤ 0 refused. At d = 0 a sharp cutter (wear flat 0)
///          has F = 0 (no cut, no force); a worn one keeps its wear-flat contact force: F(0)
///          is the intercept of the line through the two shallowest nodes (≥ 0).
enum class Extrapolation { Error, Clamp, Linear, Origin };
std::string to_string(Extrapolation e);
/// Parse "error", "clamp", "linear", "origin"; throws std::invalid_argument otherwise.
Extrapolation extrapolation_from_string(const std::string& s);

struct AxisExtrapolation {
  Extrapolation low = Extrapolation::Error, high = Extrapolation::Error;
};

/// Where the numbers came from (stored with the map file).
struct Provenance {
  std::string case_file;      ///< the case that made the map
  std::string case_hash;      ///< hash of the case text (+ overrides), hex
  std::string code_version;   ///< drillsim version + git describe
  std::string created_utc;    ///< ISO 8601
  std::string runner;         ///< point runner ("analytic", "dem_cut")
  std::string runner_doc;     ///< its parameters as text
  std::string rate_model;     ///< rock rate model of the map ("none", "C", "D", ...)
  double back_rake_deg = std::nan("");  ///< cutter geometry the map was made for (NaN: not stated)
  double chamfer_m = std::nan("");
  double wear_flat_m = 0.0;   ///< the wear state of a map without wear axis
  double cost_s = 0.0;        ///< total wall time of its points
  /// How the standard errors were estimated: "none" (exact values, SE 0), "pseudo_noise" (the
  /// analytic runner's seeded noise), "window_se" (one steady cut per point, batch-means error
  /// of its window), "replicates" (spread of replicate cuts); "" = not stated (older maps).
  std::string error_model;
};

struct ForceMapData {
  std::vector<double> speed_m_s;  ///< strictly increasing, ≥ 0, ≥ 2 nodes
  std::vector<double> doc_m;      ///< strictly increasing, > 0 (or a first node 0), ≥ 2 nodes
  std::vector<double> wear_m;     ///< empty or 1 node: no wear axis; else strictly increasing ≥ 0
  /// Row-major values, index (i_v · n_d + i_d) · n_w + i_w (n_w = 1 without a wear axis).
  std::vector<double> ft_N_m, fn_N_m, ft_se_N_m, fn_se_N_m;
  /// Correlation of the errors of Ft and Fn at each node (same index), in [-1, 1]; empty = 0.
  /// Nodes are independent of each other (each is its own cut).
  std::vector<double> ft_fn_corr;
  Provenance provenance;
  bool has_errors() const;  ///< any standard error > 0
  std::size_t size() const { return speed_m_s.size() * doc_m.size() * std::max<std::size_t>(1, wear_m.size()); }
  std::size_t index(std::size_t iv, std::size_t id, std::size_t iw) const {
    return (iv * doc_m.size() + id) * std::max<std::size_t>(1, wear_m.size()) + iw;
  }
};

/// Checks shapes, ordering and finiteness; throws std::invalid_argument naming the problem.
void validate(const ForceMapData& m);

struct MapOptions {
  SlopeRule slopes = SlopeRule::FiniteDifference;
  AxisExtrapolation speed, doc, wear;
  std::string label = "force map";  ///< used in error messages (e.g. the file name)
};

class ForceMap : public CutterForceModel {
 public:
  /// Throws std::invalid_argument for bad data or options (Origin on an axis other than the
  /// low end of the depth of cut).
  ForceMap(ForceMapData data, MapOptions opt);

  CutterForces at(double v_m_s, double doc_m, double wear_m, bool with_se = true) const override;
  Range speed_range() const override;
  Range doc_range() const override;
  double static_speed_m_s() const override;
  Range speed_data_range() const override { return {data_.speed_m_s.front(), data_.speed_m_s.back()}; }
  Range doc_data_range() const override { return {data_.doc_m.front(), data_.doc_m.back()}; }
  Range wear_data_range() const override;
  bool has_wear_axis() const override { return wear_axis_; }
  double wear_for_all_m() const override { return data_.provenance.wear_flat_m; }
  std::string describe() const override;

  const ForceMapData& data() const { return data_; }  ///< as given (without the Origin node)
  const MapOptions& options() const { return opt_; }

 private:
  ForceMapData data_;
  MapOptions opt_;
  bool wear_axis_ = false;
  std::vector<double> doc_nodes_;  ///< with the Origin node when chosen
  TensorHermite forces_;  ///< fields Ft, Fn
  TensorHermite se_;      ///< fields SE(Ft), SE(Fn)
};

}  // namespace drillsim::coupling
