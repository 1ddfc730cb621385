// PDC cutter profile: chamfer, back rake, sharp and dull variants, exact to round-off; bad
// cutter input gets a clear message.
#include "drillsim/dem/cutting_cutter.hpp"

#include "drillsim/dem/error.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <numbers>
#include <string>

using namespace drillsim::dem;

namespace {
constexpr double kTol = 1e-12;  // exact up to round-off [m] / [deg]

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ParameterError& e) {
    return e.what();
  }
  return "no ParameterError";
}

double min_y(const CutterProfile& p) {
  double m = p.y_m[0];
  for (double y : p.y_m) m = std::min(m, y);
  return m;
}

double signed_area(const CutterProfile& p) {
  double a = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const std::size_t u = (k + 1) % p.size();
    a += p.x_m[k] * p.y_m[u] - p.x_m[u] * p.y_m[k];
  }
  return 0.5 * a;
}
}  // namespace

TEST_CASE("chamfered cutter: 0.016 in 45 deg chamfer, 20 deg back rake, 16 mm face", "[cutting][cutter]") {
  const CutterGeometry g = CutterGeometry::chamfered();
  const CutterProfile p = make_cutter_profile(g);
  const double a = 0.016 * 0.0254;
  REQUIRE(p.size() == 5u);
  REQUIRE(p.chamfer_segment != CutterProfile::npos);
  CHECK(p.flat_segment == CutterProfile::npos);
  // Vertex 0 is the tip reference: the origin and the lowest point.
  CHECK(p.x_m[0] == 0.0);
  CHECK(p.y_m[0] == 0.0);
  CHECK(min_y(p) == 0.0);
  CHECK(signed_area(p) > 0.0);  // counter-clockwise
  // Chamfer: legs a along the axis and a along the face → length a√2, at 45° to the face and
  // at 45° − θ = 25° to the horizontal (rising towards the cutting direction).
  CHECK(std::abs(p.segment_length(p.chamfer_segment) - a * std::sqrt(2.0)) < kTol);
  CHECK(std::abs(p.segment_angle_deg(p.chamfer_segment) - 25.0) < kTol);
  const double face_angle = p.segment_angle_deg(p.face_segment);
  CHECK(std::abs(face_angle - 70.0) < kTol);  // face 20° from the vertical, leaning forward
  CHECK(std::abs((face_angle - p.segment_angle_deg(p.chamfer_segment)) - 45.0) < kTol);
  // The face is the cylinder's diameter minus the chamfer's leg on it.
  CHECK(std::abs(p.segment_length(p.face_segment) - (16e-3 - a)) < kTol);
  // Clearance side (the segment into vertex 0) rises backwards at the back-rake angle.
  const std::size_t clear = p.size() - 1;
  CHECK(std::abs(p.segment_angle_deg(clear) - (-20.0)) < kTol);  // from the back corner down to the tip
  CHECK(std::abs(p.segment_length(clear) - (8e-3 - a)) < kTol);
  // Foremost point at a given height lies on the face: x = (y − y_P2)·tan θ + x_P2.
  const double y = 1.5e-3;
  const double x2 = p.x_m[p.face_segment], y2 = p.y_m[p.face_segment];
  CHECK(std::abs(p.front_x_below(y) - (x2 + (y - y2) * std::tan(20.0 * std::numbers::pi / 180))) < kTol);
}

TEST_CASE("sharp cutter: the face starts at the tip", "[cutting][cutter]") {
  const CutterProfile p = make_cutter_profile(CutterGeometry::sharp());
  REQUIRE(p.size() == 4u);
  CHECK(p.chamfer_segment == CutterProfile::npos);
  CHECK(p.face_segment == 0u);
  CHECK(std::abs(p.segment_length(0) - 16e-3) < kTol);
  CHECK(std::abs(p.segment_angle_deg(0) - 70.0) < kTol);
  CHECK(std::abs(p.segment_angle_deg(p.size() - 1) - (-20.0)) < kTol);
  // Back rake 30°: face at 60° to the horizontal.
  CutterGeometry g = CutterGeometry::sharp();
  g.back_rake_deg = 30.0;
  CHECK(std::abs(make_cutter_profile(g).segment_angle_deg(0) - 60.0) < kTol);
}

TEST_CASE("dull cutter: horizontal wear flat of the given length at the bottom", "[cutting][cutter]") {
  for (double w : {0.3e-3, 1e-3, 2.5e-3}) {
    const CutterProfile p = make_cutter_profile(CutterGeometry::dull(w));
    REQUIRE(p.flat_segment != CutterProfile::npos);
    INFO("flat " << w);
    CHECK(std::abs(p.segment_length(p.flat_segment) - w) < 1e-12);
    CHECK(p.segment_angle_deg(p.flat_segment) == 0.0);  // exactly horizontal, towards +x
    CHECK(p.flat_segment == p.size() - 1);               // ends at the tip (its front end)
    CHECK(min_y(p) == 0.0);
    CHECK(std::abs(p.segment_angle_deg(p.face_segment) - 70.0) < kTol);
    // Sharp profile cut at height h: flat = h (tan θ + cot θ) → h = w sin θ cos θ.
    const double th = 20.0 * std::numbers::pi / 180.0;
    CHECK(std::abs(p.wear_height_m - w * std::sin(th) * std::cos(th)) < 1e-12);
  }
  // A chamfered cutter with a small flat keeps the rest of its chamfer.
  CutterGeometry g = CutterGeometry::chamfered();
  g.wear_flat_m = 0.2e-3;
  const CutterProfile p = make_cutter_profile(g);
  CHECK(p.chamfer_segment != CutterProfile::npos);
  CHECK(std::abs(p.segment_angle_deg(p.chamfer_segment) - 25.0) < kTol);
  CHECK(std::abs(p.segment_length(p.flat_segment) - 0.2e-3) < 1e-12);
}

TEST_CASE("cutter mesh: tip at the requested point, profile translated", "[cutting][cutter]") {
  const CutterProfile p = make_cutter_profile(CutterGeometry::chamfered());
  WallLaw law;
  law.friction = 0.4;
  const MeshWall m = cutter_mesh(p, 0.01, 0.02, law);
  CHECK(m.closed);
  CHECK(m.x_m[0] == 0.01);
  CHECK(m.y_m[0] == 0.02);
  CHECK(m.pivot_x_m == 0.01);
  CHECK(m.pivot_y_m == 0.02);
  for (std::size_t k = 0; k < p.size(); ++k) {
    CHECK(std::abs(m.x_m[k] - 0.01 - p.x_m[k]) < kTol);
    CHECK(std::abs(m.y_m[k] - 0.02 - p.y_m[k]) < kTol);
  }
  CHECK(m.law.friction == 0.4);
  CHECK(p.distance(0.0, -1e-3) == Approx(1e-3));  // below the tip
}

TEST_CASE("bad cutter input gets a clear message", "[cutting][cutter][errors]") {
  CutterGeometry g;
  g.back_rake_deg = 60.0;
  std::string m = message_of([&] { make_cutter_profile(g); });
  CHECK(m.find("back_rake_deg") != std::string::npos);
  CHECK(m.find("60") != std::string::npos);
  CHECK(m.find("[1, 45]") != std::string::npos);
  g = CutterGeometry{};
  g.chamfer_size_m = 5e-3;  // more than half of the 8 mm body
  m = message_of([&] { make_cutter_profile(g); });
  CHECK(m.find("chamfer_size_m") != std::string::npos);
  CHECK(m.find("larger than the cutter") != std::string::npos);
  g = CutterGeometry{};
  g.diameter_m = 4e-3;
  g.chamfer_size_m = 3e-3;
  g.length_m = 20e-3;
  m = message_of([&] { make_cutter_profile(g); });
  CHECK(m.find("larger than the cutter") != std::string::npos);
  g = CutterGeometry::dull(20e-3);
  m = message_of([&] { make_cutter_profile(g); });
  CHECK(m.find("wear_flat_m") != std::string::npos);
  g = CutterGeometry{};
  g.chamfer_angle_deg = 89.0;
  CHECK(message_of([&] { make_cutter_profile(g); }).find("chamfer_angle_deg") != std::string::npos);
}
