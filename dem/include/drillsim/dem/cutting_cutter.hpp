#pragma once
// PDC cutter profile in the 2D cutting plane (seed §2.2, §3.1 Fig. 6; docs/DESIGN.md §2 "Cutter").
//
// The 2D section is the plane through the cutter axis that contains the cutting direction. The
// cutter is a cylinder of diameter D and length L; in the section it is a D × L rectangle whose
// short side of length D (the cutter's vertical extent) is the cutting face. Frame of the
// profile: x = cutting direction (the cutter moves towards +x), y = up (away from the rock),
// origin = the tip reference point (below). Back rake θ tilts the cylinder so that the face
// leans FORWARD: from the cutting edge E the face rises along e_f = (sin θ, cos θ), and the
// cylinder axis runs back from the face along e_b = (−cos θ, sin θ), which also makes the
// clearance angle θ under the cutter body. The face therefore looks forward and down, along its
// outward normal (cos θ, −sin θ): the rock in front pushes the cutter back (Ft) and up (Fn), as
// for the negative rake of real PDC cutters.
//
// Vertices (counter-clockwise, a closed convex polygon; vertex 0 is always the tip reference):
//   chamfered: P1 = E + a e_b, P2 = E + (a / tan α) e_f, T = E + D e_f, T + L e_b, E + L e_b,
//              a = chamfer size measured along the cutter axis (the industry "0.016 in × 45°"),
//              α = angle between the chamfer and the face (45° → both legs equal a and the
//              chamfer, of length a/sin α, rises at 45° − θ to the horizontal);
//   sharp:     E, T, T + L e_b, E + L e_b (no chamfer: the face meets the clearance side at E);
//   dull:      the profile above is cut by a horizontal wear plane at the height where the flat
//              (the chord of the profile) has the given length; the flat is the bottom segment.
// Tip reference (origin, vertex 0): the lowest point of the profile (P1, E, or the FRONT end of
// the wear flat). The depth of cut is measured from the rock's top surface down to it.
#include "drillsim/dem/walls.hpp"

#include <cstddef>
#include <string>
#include <vector>

namespace drillsim::dem {

inline constexpr double kInch_m = 0.0254;

struct CutterGeometry {
  double diameter_m = 16e-3;          ///< D (seed §2.2: 16 mm); [1 mm, 100 mm]
  double length_m = 8e-3;             ///< L along the axis (body behind the face); [1 mm, 100 mm]
  double back_rake_deg = 20.0;        ///< θ (seed §2.2: 20°); [1°, 45°]
  double chamfer_size_m = 0.016 * kInch_m;  ///< a along the axis (seed: 0.016 in); 0 = sharp
  double chamfer_angle_deg = 45.0;    ///< α between chamfer and face; [10°, 80°]
  double wear_flat_m = 0.0;           ///< horizontal wear-flat length; 0 = none

  static CutterGeometry chamfered() { return {}; }  ///< seed §2.2 cutter
  static CutterGeometry sharp() {
    CutterGeometry g;
    g.chamfer_size_m = 0.0;
    return g;
  }
  /// Worn cutter: no chamfer, a horizontal wear flat of the given length at the bottom.
  static CutterGeometry dull(double wear_flat_m = 1e-3) {
    CutterGeometry g = sharp();
    g.wear_flat_m = wear_flat_m;
    return g;
  }
  /// This cutter worn: dull(wear_m) with this diameter, length and back rake.
  CutterGeometry worn(double wear_m) const {
    CutterGeometry g = dull(wear_m);
    g.diameter_m = diameter_m;
    g.length_m = length_m;
    g.back_rake_deg = back_rake_deg;
    return g;
  }
  /// Throws ParameterError (back rake out of range, chamfer larger than the cutter, wear flat
  /// longer than the profile allows, ...).
  void validate(const std::string& prefix = "cutter.") const;
};

/// The closed polygon of the cutter in its own frame (see the file comment).
struct CutterProfile {
  std::vector<double> x_m, y_m;  ///< counter-clockwise; vertex 0 = tip reference = (0, 0)
  std::size_t face_segment = 0;  ///< segment k runs from vertex k to vertex k+1 (mod n)
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);
  std::size_t chamfer_segment = npos;
  std::size_t flat_segment = npos;
  double wear_height_m = 0.0;    ///< height of the wear plane above the unworn lowest point

  std::size_t size() const { return x_m.size(); }
  double segment_length(std::size_t k) const;
  /// Angle of segment k (vertex k → k+1) to +x, in degrees, in (−180°, 180°].
  double segment_angle_deg(std::size_t k) const;
  /// Foremost x of the profile at or below height y (for placing the cutter in front of a block).
  double front_x_below(double y_m) const;
  /// Rearmost x of the profile at or below height y.
  double rear_x_below(double y_m) const;
  /// Distance from (x, y) to the profile boundary (0 on it), in the profile frame.
  double distance(double x_m, double y_m) const;
};

CutterProfile make_cutter_profile(const CutterGeometry& g);

/// The profile as a closed mesh wall with its tip reference at (tip_x, tip_y) in the world; the
/// pivot is the tip, so the tip is exactly the mesh's vertex 0 as it moves.
MeshWall cutter_mesh(const CutterProfile& p, double tip_x_m, double tip_y_m, const WallLaw& law);

}  // namespace drillsim::dem
