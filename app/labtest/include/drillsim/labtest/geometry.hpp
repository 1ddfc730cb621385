#pragma once
// Area of cut of a single PDC cutter cutting its own groove (single-cutter lab test, seed paper
// §2.1: "the cutting area can be geometrically calculated from the displacement signal").
//
// Frames and units (SI): x = cutting direction (tangential), y = lateral (radial on the rock
// track), z = up. The area of cut is the cross-section, normal to x, of the rock the cutter
// removes: the cutter's shadow along x (its lower outline in the y-z plane) between the current
// penetration and the groove left by the previous passes. Derivation and assumptions:
// docs/CUTTER_TEST.md "Area of cut".
#include <Eigen/Dense>

namespace drillsim::labtest {

/// A cylindrical cutter with a conical edge chamfer, mounted at a back rake, no side rake.
struct CutterGeometry {
  double diameter_m = 0.016;                     ///< cutter (table) diameter
  double chamfer_width_m = 0.0004064;            ///< radial width of the chamfer (0.016 in)
  double chamfer_angle_rad = 0.785398163397448;  ///< chamfer angle from the face plane (45 deg)
  double back_rake_rad = 0.349065850398866;      ///< back rake (20 deg), face tilted forward-down
};

/// The cutter's lower outline in the y-z plane and the cut areas derived from it. Everything
/// is computed from the 3D surfaces (face disc, chamfer cone, cylinder side), never from a
/// closed form, so that the closed forms in the tests are an independent check.
class CutterProfile {
 public:
  /// Throws std::invalid_argument on a non-physical geometry (diameter <= 0, chamfer width
  /// outside [0, radius), chamfer angle outside (0, 90) deg, back rake outside [0, 90) deg).
  explicit CutterProfile(const CutterGeometry& g);

  const CutterGeometry& geometry() const { return g_; }
  double radius_m() const { return r_; }
  /// Height of the lower outline above its lowest point at lateral offset y (|y| <= radius).
  double height(double y) const;
  /// Height of the outline at |y| = radius; above it the shadow is the full width 2 r.
  double side_height_m() const { return h_side_; }
  /// Lateral half-width of the outline at height h above the lowest point (0 <= h).
  double half_width(double h) const;
  /// S(h): area of the shadow below height h above its lowest point (the area cut from a
  /// flat surface at penetration h) [m2]. S(h <= 0) = 0; linear with slope 2 r above
  /// side_height_m().
  double segment_area(double h) const;
  /// Area of cut at penetration depth below the original surface when the deepest earlier
  /// pass on this track reached groove_depth: S(depth) - S(max(groove, 0)), 0 when the cutter
  /// is not below the groove bottom. Same profile and track for every pass (§2.1).
  double area_of_cut(double depth_m, double groove_depth_m) const;

 private:
  double outline_z(double y) const;  ///< lower outline relative to the face centre
  CutterGeometry g_;
  double r_ = 0, r_face_ = 0, rake_ = 0, chamfer_tan_ = 0, z_min_ = 0, h_side_ = 0;
};

/// Closed forms used by the tests and the docs: circular segment of depth h in a circle of
/// radius R, and the segment of depth h (along the b axis) of an ellipse with semi-axes a, b.
double circular_segment_area(double radius, double h);
double elliptic_segment_area(double a, double b, double h);

/// The cut along a record: for each sample (rock rotation angle, unwrapped and non-decreasing,
/// and cutter penetration below the original surface) the depth of the groove left by the
/// earlier revolutions at that angle, the depth of cut (>= 0) and the area of cut. The groove at
/// angle theta is the deepest earlier pass there: G(theta) = max(0, D(theta - 2 pi), G(theta - 2
/// pi)), linearly interpolated in the record (0 during the first revolution: a flat surface).
struct CutTrack {
  Eigen::VectorXd groove_depth_m, doc_m, aoc_m2;
};
CutTrack cut_track(const CutterProfile& p, const Eigen::VectorXd& angle_rad,
                   const Eigen::VectorXd& depth_m);

}  // namespace drillsim::labtest
