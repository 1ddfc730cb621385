// PDC cutter profile (see cutting_cutter.hpp for the 2D geometry).
#include "drillsim/dem/cutting_cutter.hpp"

#include "drillsim/dem/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace drillsim::dem {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

enum Label : int { kChamfer, kFace, kTop, kBack, kClearance, kFlat };

// Polygon with a feature label per segment (segment k: vertex k → k+1).
struct Poly {
  std::vector<double> x, y;
  std::vector<int> label;
};

// Unworn polygon, counter-clockwise, corner E of the face and the clearance side at (0, 0).
Poly unworn(const CutterGeometry& g) {
  const double th = g.back_rake_deg * kDeg;
  const double fx = std::sin(th), fy = std::cos(th);   // e_f: up the face
  const double bx = -std::cos(th), by = std::sin(th);  // e_b: back along the axis
  const double D = g.diameter_m, L = g.length_m;
  Poly p;
  auto add = [&](double x, double y, int label) {
    p.x.push_back(x);
    p.y.push_back(y);
    p.label.push_back(label);
  };
  if (g.chamfer_size_m > 0.0) {
    const double a = g.chamfer_size_m, af = a / std::tan(g.chamfer_angle_deg * kDeg);
    add(a * bx, a * by, kChamfer);  // P1 on the clearance side
    add(af * fx, af * fy, kFace);   // P2 on the face
  } else {
    add(0.0, 0.0, kFace);  // E
  }
  add(D * fx, D * fy, kTop);  // T, top of the face
  add(D * fx + L * bx, D * fy + L * by, kBack);
  add(L * bx, L * by, kClearance);
  return p;
}

// Chord of the convex polygon at height y: [xl, xr]; false when y is outside it.
bool chord(const Poly& p, double y, double& xl, double& xr) {
  xl = std::numeric_limits<double>::infinity();
  xr = -xl;
  const std::size_t n = p.x.size();
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t u = (k + 1) % n;
    const double y0 = p.y[k], y1 = p.y[u];
    if ((y < std::min(y0, y1)) || (y > std::max(y0, y1)) || y0 == y1) continue;
    const double x = p.x[k] + (y - y0) / (y1 - y0) * (p.x[u] - p.x[k]);
    xl = std::min(xl, x);
    xr = std::max(xr, x);
  }
  return xr >= xl;
}

// Keep the part of the convex polygon with y ≥ yc (Sutherland–Hodgman, one half-plane).
Poly clip_below(const Poly& p, double yc) {
  Poly out;
  const std::size_t n = p.x.size();
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t u = (k + 1) % n;
    const bool in0 = p.y[k] >= yc, in1 = p.y[u] >= yc;
    if (in0) {
      out.x.push_back(p.x[k]);
      out.y.push_back(p.y[k]);
      out.label.push_back(p.label[k]);
    }
    if (in0 != in1) {
      const double s = (yc - p.y[k]) / (p.y[u] - p.y[k]);
      out.x.push_back(p.x[k] + s * (p.x[u] - p.x[k]));
      out.y.push_back(yc);  // exactly horizontal
      // Leaving the kept side: the next kept point is on the wear plane, so this is the flat.
      out.label.push_back(in0 ? kFlat : p.label[k]);
    }
  }
  return out;
}

// Height above the lowest point at which the chord has length w (chord length is concave in y
// for a convex polygon, so it rises monotonically from the lowest point to the lowest
// clearance-side vertex; search only there).
double wear_height(const Poly& p, double w, double& max_flat) {
  double ymin = *std::min_element(p.y.begin(), p.y.end());
  // Highest y up to which the chord still grows: the second-lowest vertex height.
  std::vector<double> ys = p.y;
  std::sort(ys.begin(), ys.end());
  const double ytop = ys[1];
  double xl, xr;
  chord(p, ytop, xl, xr);
  max_flat = xr - xl;
  if (w >= max_flat) return -1.0;
  double lo = ymin, hi = ytop;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    chord(p, mid, xl, xr);
    (xr - xl < w ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi) - ymin;
}
}  // namespace

void CutterGeometry::validate(const std::string& pre) const {
  require_range(pre + "diameter_m", diameter_m, 1e-3, 0.1);
  require_range(pre + "length_m", length_m, 1e-3, 0.1);
  require_range(pre + "back_rake_deg", back_rake_deg, 1.0, 45.0);
  require_non_negative(pre + "chamfer_size_m", chamfer_size_m);
  require_non_negative(pre + "wear_flat_m", wear_flat_m);
  if (chamfer_size_m > 0.0) {
    require_range(pre + "chamfer_angle_deg", chamfer_angle_deg, 10.0, 80.0);
    const double af = chamfer_size_m / std::tan(chamfer_angle_deg * kDeg);
    if (chamfer_size_m >= 0.5 * length_m)
      throw ParameterError(pre + "chamfer_size_m", chamfer_size_m, "< half the cutter length " + std::to_string(0.5 * length_m) + " m",
                           "the chamfer is larger than the cutter");
    if (af >= 0.5 * diameter_m)
      throw ParameterError(pre + "chamfer_size_m", chamfer_size_m,
                           "a chamfer whose leg on the face, size/tan(angle) = " + std::to_string(af) +
                               " m, is < half the diameter " + std::to_string(0.5 * diameter_m) + " m",
                           "the chamfer is larger than the cutter");
  }
  if (wear_flat_m > 0.0) {
    double max_flat = 0.0;
    if (wear_height(unworn(*this), wear_flat_m, max_flat) < 0.0)
      throw ParameterError(pre + "wear_flat_m", wear_flat_m, "< " + std::to_string(max_flat) + " m",
                           "the longest wear flat below the cutter's back corner for this diameter, length and rake");
  }
}

CutterProfile make_cutter_profile(const CutterGeometry& g) {
  g.validate();
  Poly p = unworn(g);
  CutterProfile out;
  if (g.wear_flat_m > 0.0) {
    double max_flat = 0.0;
    const double h = wear_height(p, g.wear_flat_m, max_flat);
    const double ymin = *std::min_element(p.y.begin(), p.y.end());
    p = clip_below(p, ymin + h);
    out.wear_height_m = h;
  }
  // Rotate so that vertex 0 is the lowest point (the front one on a flat) and shift it to (0, 0).
  const std::size_t n = p.x.size();
  std::size_t k0 = 0;
  for (std::size_t k = 1; k < n; ++k)
    if (p.y[k] < p.y[k0] || (p.y[k] == p.y[k0] && p.x[k] > p.x[k0])) k0 = k;
  const double ox = p.x[k0], oy = p.y[k0];
  for (std::size_t k = 0; k < n; ++k) {
    out.x_m.push_back(p.x[(k0 + k) % n] - ox);  // exact 0 at k = 0
    out.y_m.push_back(p.y[(k0 + k) % n] - oy);
  }
  out.y_m[0] = 0.0;
  out.x_m[0] = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const int lab = p.label[(k0 + k) % n];
    if (lab == kFace) out.face_segment = k;
    if (lab == kChamfer) out.chamfer_segment = k;
    if (lab == kFlat) out.flat_segment = k;
  }
  return out;
}

double CutterProfile::segment_length(std::size_t k) const {
  const std::size_t u = (k + 1) % size();
  return std::hypot(x_m[u] - x_m[k], y_m[u] - y_m[k]);
}

double CutterProfile::segment_angle_deg(std::size_t k) const {
  const std::size_t u = (k + 1) % size();
  return std::atan2(y_m[u] - y_m[k], x_m[u] - x_m[k]) / kDeg;
}

double CutterProfile::front_x_below(double y) const {
  Poly p{x_m, y_m, {}};
  double best = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < size(); ++k)
    if (y_m[k] <= y) best = std::max(best, x_m[k]);
  double xl, xr;
  if (chord(p, y, xl, xr)) best = std::max(best, xr);
  return best;
}

double CutterProfile::rear_x_below(double y) const {
  Poly p{x_m, y_m, {}};
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < size(); ++k)
    if (y_m[k] <= y) best = std::min(best, x_m[k]);
  double xl, xr;
  if (chord(p, y, xl, xr)) best = std::min(best, xl);
  return best;
}

double CutterProfile::distance(double x, double y) const {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < size(); ++k) {
    const std::size_t u = (k + 1) % size();
    const double ex = x_m[u] - x_m[k], ey = y_m[u] - y_m[k];
    const double s = std::clamp(((x - x_m[k]) * ex + (y - y_m[k]) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
    best = std::min(best, std::hypot(x - x_m[k] - s * ex, y - y_m[k] - s * ey));
  }
  return best;
}

MeshWall cutter_mesh(const CutterProfile& p, double tip_x, double tip_y, const WallLaw& law) {
  MeshWall m;
  for (std::size_t k = 0; k < p.size(); ++k) {
    m.x_m.push_back(tip_x + p.x_m[k]);
    m.y_m.push_back(tip_y + p.y_m[k]);
  }
  m.x_m[0] = tip_x;  // exactly the pivot
  m.y_m[0] = tip_y;
  m.closed = true;
  m.pivot_x_m = tip_x;
  m.pivot_y_m = tip_y;
  m.law = law;
  return m;
}

}  // namespace drillsim::dem
