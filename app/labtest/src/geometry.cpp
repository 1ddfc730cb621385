// Cutter outline, segment areas (GSL quadrature and root finding) and the groove-tracking cut
// along a record. Derivation: docs/CUTTER_TEST.md "Area of cut".
#include "drillsim/labtest/geometry.hpp"

#include "gsl_util.hpp"

#include <gsl/gsl_integration.h>
#include <gsl/gsl_roots.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

namespace drillsim::labtest {

CutterProfile::CutterProfile(const CutterGeometry& g) : g_(g) {
  gsl_init();
  if (!(g.diameter_m > 0) || !std::isfinite(g.diameter_m))
    throw std::invalid_argument("cutter diameter must be > 0");
  r_ = 0.5 * g.diameter_m;
  if (!(g.chamfer_width_m >= 0 && g.chamfer_width_m < r_))
    throw std::invalid_argument("chamfer width must be in [0, cutter radius)");
  if (!(g.chamfer_angle_rad > 0 && g.chamfer_angle_rad < M_PI / 2))
    throw std::invalid_argument("chamfer angle must be in (0, 90) deg");
  if (!(g.back_rake_rad >= 0 && g.back_rake_rad < M_PI / 2))
    throw std::invalid_argument("back rake must be in [0, 90) deg");
  r_face_ = r_ - g.chamfer_width_m;
  rake_ = g.back_rake_rad;
  chamfer_tan_ = std::tan(g.chamfer_angle_rad);
  z_min_ = outline_z(0.0);
  h_side_ = outline_z(r_) - z_min_;
}

// A point of the cutter at radius rho from its axis, polar angle phi in the face plane and
// distance s behind the face projects to y = rho cos(phi), z = rho sin(phi) cos(beta) +
// s sin(beta) (face centre at the origin; the body behind the face rises at the clearance angle
// beta). The lowest point at lateral y on the circle of radius rho is at sin(phi) =
// -sqrt(1 - y^2/rho^2). Face disc: s = 0, lowest at its rim rho = r_face; cylinder side: rho = r,
// lowest at the back of the chamfer s = w tan(alpha); chamfer cone: s = (rho - r_face) tan(alpha).
// So z(y) = min over rho in [max(|y|, r_face), r] of
//   f(rho) = -cos(beta) sqrt(rho^2 - y^2) + (rho - r_face) tan(alpha) sin(beta),
// which is convex in rho with a stationary point where rho / sqrt(rho^2 - y^2) = tan(alpha)
// tan(beta) =: T. For T <= 1 (alpha + beta <= 90 deg, e.g. 45 + 20) f falls all the way to
// rho = r: the outline is the ellipse of the cylinder's rim, lifted by w tan(alpha) sin(beta).
double CutterProfile::outline_z(double y) const {
  const double ay = std::min(std::fabs(y), r_);
  const double lo = std::max(ay, r_face_), hi = r_;
  const double T = chamfer_tan_ * std::tan(rake_);
  double rho = hi;
  if (T > 1.0) rho = std::clamp(ay * T / std::sqrt(T * T - 1.0), lo, hi);
  const double root = std::sqrt(std::max(0.0, rho * rho - ay * ay));
  return -std::cos(rake_) * root + (rho - r_face_) * chamfer_tan_ * std::sin(rake_);
}

double CutterProfile::height(double y) const {
  return outline_z(y) - z_min_;
}

namespace {

struct RootFsolver {
  gsl_root_fsolver* s;
  RootFsolver() : s(gsl_root_fsolver_alloc(gsl_root_fsolver_brent)) {
    if (!s) throw std::bad_alloc();
  }
  ~RootFsolver() { gsl_root_fsolver_free(s); }
  RootFsolver(const RootFsolver&) = delete;
  RootFsolver& operator=(const RootFsolver&) = delete;
};

struct Workspace {
  gsl_integration_workspace* w;
  explicit Workspace(std::size_t n) : w(gsl_integration_workspace_alloc(n)) {
    if (!w) throw std::bad_alloc();
  }
  ~Workspace() { gsl_integration_workspace_free(w); }
  Workspace(const Workspace&) = delete;
  Workspace& operator=(const Workspace&) = delete;
};

struct HeightArgs {
  const CutterProfile* p;
  double h;
};

double height_minus_h(double y, void* v) {
  const auto* a = static_cast<const HeightArgs*>(v);
  return a->p->height(y) - a->h;
}

double h_minus_height(double y, void* v) {
  return -height_minus_h(y, v);
}

}  // namespace

double CutterProfile::half_width(double h) const {
  if (!(h > 0)) return 0.0;
  if (h >= h_side_) return r_;
  HeightArgs args{this, h};
  gsl_function F{&height_minus_h, &args};
  RootFsolver solver;
  gsl_root_fsolver_set(solver.s, &F, 0.0, r_);
  double lo = 0.0, hi = r_;
  for (int it = 0; it < 200; ++it) {
    gsl_root_fsolver_iterate(solver.s);
    lo = gsl_root_fsolver_x_lower(solver.s);
    hi = gsl_root_fsolver_x_upper(solver.s);
    if (gsl_root_test_interval(lo, hi, 1e-15 * r_, 1e-14) == GSL_SUCCESS) break;
  }
  return 0.5 * (lo + hi);
}

double CutterProfile::segment_area(double h) const {
  if (!(h > 0)) return 0.0;
  const double hh = std::min(h, h_side_);
  const double yh = half_width(hh);
  HeightArgs args{this, hh};
  gsl_function F{&h_minus_height, &args};
  double I = 0, err = 0;
  std::size_t neval = 0;
  // Non-adaptive Gauss-Kronrod first (smooth integrand); the adaptive QAGS handles the
  // square-root edge of the outline at |y| = r when the cut reaches the side.
  const double epsabs = 1e-15 * r_ * r_;
  if (gsl_integration_qng(&F, 0.0, yh, epsabs, 1e-11, &I, &err, &neval) != GSL_SUCCESS) {
    Workspace ws(500);
    const int rc = gsl_integration_qags(&F, 0.0, yh, epsabs, 1e-11, 500, ws.w, &I, &err);
    if (rc != GSL_SUCCESS && rc != GSL_EROUND)
      throw std::runtime_error("segment area: GSL quadrature failed (" +
                               std::string(gsl_strerror(rc)) + ")");
  }
  double S = 2.0 * I;
  if (h > h_side_) S += 2.0 * r_ * (h - h_side_);
  return S;
}

double CutterProfile::area_of_cut(double depth_m, double groove_depth_m) const {
  const double g = std::max(groove_depth_m, 0.0);
  if (!(depth_m > g)) return 0.0;
  return segment_area(depth_m) - segment_area(g);
}

double circular_segment_area(double R, double h) {
  if (!(h > 0)) return 0.0;
  if (h >= 2 * R) return M_PI * R * R;
  // R^2 / 2 (phi - sin phi) with the central angle phi = 4 asin(sqrt(h / 2R)); phi - sin phi by
  // its series for small phi, where the direct difference cancels.
  const double phi = 4 * std::asin(std::sqrt(0.5 * h / R));
  double d = phi - std::sin(phi);
  if (phi < 0.5) {
    const double p2 = phi * phi;
    d = phi * p2 / 6 * (1 - p2 / 20 * (1 - p2 / 42 * (1 - p2 / 72 * (1 - p2 / 110))));
  }
  return 0.5 * R * R * d;
}

double elliptic_segment_area(double a, double b, double h) {
  // The ellipse is the circle of radius b stretched by a / b along the chord.
  return a / b * circular_segment_area(b, h);
}

CutTrack cut_track(const CutterProfile& p, const Eigen::VectorXd& angle,
                   const Eigen::VectorXd& depth) {
  const Eigen::Index n = angle.size();
  if (depth.size() != n) throw std::invalid_argument("cut_track: angle and depth sizes differ");
  CutTrack c;
  c.groove_depth_m.setZero(n);
  c.doc_m.setZero(n);
  c.aoc_m2.setZero(n);
  const double turn = 2.0 * M_PI;
  Eigen::Index j = 0;  // last sample with angle <= angle[i] - 2 pi (moves forward only)
  for (Eigen::Index i = 0; i < n; ++i) {
    const double th = angle[i] - turn;
    double g = 0.0;
    if (n > 0 && th >= angle[0]) {
      while (j + 1 < i && angle[j + 1] <= th) ++j;
      double d_prev = depth[j], g_prev = c.groove_depth_m[j];
      if (j + 1 < i && angle[j + 1] > angle[j]) {
        const double u = (th - angle[j]) / (angle[j + 1] - angle[j]);
        d_prev += u * (depth[j + 1] - depth[j]);
        g_prev += u * (c.groove_depth_m[j + 1] - c.groove_depth_m[j]);
      }
      g = std::max({0.0, d_prev, g_prev});
    }
    c.groove_depth_m[i] = g;
    c.doc_m[i] = std::max(0.0, depth[i] - g);
    c.aoc_m2[i] = p.area_of_cut(depth[i], g);
  }
  return c;
}

}  // namespace drillsim::labtest
