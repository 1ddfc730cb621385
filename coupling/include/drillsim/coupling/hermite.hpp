#pragma once
// Tensor-product cubic Hermite interpolation on a rectilinear grid (1 to 3 axes) with
// continuous first derivatives everywhere (C¹), used for the force maps.
//
// Node data: the values F and, for every subset of axes, the mixed partial derivative
// ∂^|S|F/∏_{a∈S}∂x_a at every node, obtained by applying a 1-D slope rule along each axis in
// turn. Inside a cell the interpolant is the tensor product of the 1-D cubic Hermite bases
// (h00, h10, h01, h11) over the cell's 2^k corners. Along a cell face the interpolant and its
// normal derivative depend only on that face's corner data, so neighbouring cells join with
// continuous value and gradient whatever the slope rule (the bicubic Hermite patch argument,
// e.g. Fritsch & Carlson 1985, SIAM J. Numer. Anal. 22(2) 386–400).
//
// Slope rules along one axis (x_0 < … < x_{n−1}, h_i = x_{i+1} − x_i, δ_i = (f_{i+1} − f_i)/h_i):
//  - FiniteDifference: the derivative of the parabola through three neighbouring nodes
//    (one-sided at the ends; δ_0 when n = 2). Linear in the data, exact for quadratics, so the
//    interpolant reproduces polynomials of degree ≤ 2 per axis, its values converge as O(h³)
//    and its first derivatives as O(h²). With linear slopes the result is exactly the tensor
//    product of 1-D interpolants (independent of the axis order).
//  - Monotone: Fritsch–Carlson/Brodlie weighted harmonic mean (zero at local extrema), with
//    the shape-preserving three-point end slopes (Fritsch & Carlson 1980, SIAM J. Numer. Anal.
//    17(2) 238–246; Fritsch & Butland 1984, SIAM J. Sci. Stat. Comput. 5(2) 300–304; Moler,
//    Numerical Computing with MATLAB §3.4). No overshoot along a grid line of monotone data;
//    the slopes are nonlinear in the data (mixed partials take the rule along each axis in
//    increasing axis order), order O(h³) in smooth monotone regions, lower at extrema.
//
// Outside the grid along an axis the caller picks, per end: Linear (value + edge slope × the
// distance, C¹ at the edge) or Clamp (the edge value, derivative zero outside: C⁰ at the
// edge). Range errors are the caller's (ForceMap names the quantity and the range).
#include <array>
#include <cstddef>
#include <vector>

namespace drillsim::coupling {

enum class SlopeRule { FiniteDifference, Monotone };

/// Outside-the-grid behaviour at one end of one axis (for TensorHermite::eval).
enum class EdgeMode { Linear, Clamp };

/// Node slopes m_i of the 1-D data f_i (n ≥ 2, x strictly increasing); strided access so that
/// a tensor grid line can be processed in place.
void node_slopes(const double* x, std::size_t n, const double* f, std::ptrdiff_t fstride, double* m,
                 std::ptrdiff_t mstride, SlopeRule rule);

class TensorHermite {
 public:
  static constexpr int kMaxDims = 3;
  TensorHermite() = default;
  /// axes: 1–3 strictly increasing node vectors (each ≥ 2 nodes); values row-major with the
  /// last axis fastest. Throws std::invalid_argument on bad shapes.
  TensorHermite(std::vector<std::vector<double>> axes, const std::vector<double>& values, SlopeRule rule);
  /// Several fields on the same grid, evaluated together (they share the cell search and the
  /// basis weights).
  TensorHermite(std::vector<std::vector<double>> axes, const std::vector<std::vector<double>>& fields, SlopeRule rule);

  int dims() const { return static_cast<int>(axes_.size()); }
  int fields() const { return nf_; }
  const std::vector<double>& axis(int a) const { return axes_[a]; }
  /// Field 0 at x (dims() entries); grad (optional, dims() entries) receives ∂f/∂x_a. Points
  /// outside the grid along axis a use lo[a] below x_0 and hi[a] above x_{n−1}.
  double eval(const double* x, double* grad, const EdgeMode* lo, const EdgeMode* hi) const;
  /// Every field: f[field], grad[field · dims() + a] (grad may be null).
  void eval_all(const double* x, const EdgeMode* lo, const EdgeMode* hi, double* f, double* grad) const;
  /// Multilinear interpolation of field `field`'s node values (clamped outside): for standard
  /// errors, which need positivity, not smoothness.
  double eval_linear(const double* x, int field = 0) const;

 private:
  std::vector<std::vector<double>> axes_;
  std::vector<std::size_t> stride_;
  int nf_ = 0;
  /// Node-major: d_[(node · nf + field) · 2^k + mask], mask = the axes of the mixed partial.
  std::vector<double> d_;
  std::vector<std::size_t> corner_off_;  ///< node offset of each cell corner from corner 0
  std::vector<unsigned char> slot_;      ///< (corner, mask) → position in the contraction tensor
};

}  // namespace drillsim::coupling
