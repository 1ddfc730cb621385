// The parameter descriptors (params/descriptor.hpp, docs/DESIGN.md §7): a range violation
// carries the field and the range as data, the case defaults round-trip through the members,
// enum names parse and unknown names are refused naming the allowed ones.
#include "drillsim/dem/cutting.hpp"
#include "drillsim/dem/cutting_control.hpp"
#include "drillsim/dem/generator.hpp"
#include "drillsim/dem/laws.hpp"
#include "drillsim/dem/simulation.hpp"
#include "drillsim/drillstring/bit_rock.hpp"
#include "drillsim/drillstring/string_model.hpp"
#include "drillsim/params/descriptor.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <set>

namespace params = drillsim::params;
namespace dem = drillsim::dem;
namespace ds = drillsim::ds;

namespace {

enum class Colour { Red, Green, Blue };

/// A struct of every kind, described as a library would describe it.
struct Toy {
  double length_m = 1.0;
  struct Inner {
    double value = 0.0;
  } inner;
  int count = 3;
  bool on = false;
  Colour colour = Colour::Red;
  std::string label = "x";
  std::vector<double> ratios{0.1};
  static const params::Descriptor<Toy>& descriptor() {
    static const params::Descriptor<Toy> d{
        "toy.",
        {params::real<&Toy::length_m>("length_m", "m", 2.0, 0, 10, "a length", true),
         params::real<&Toy::inner, &Inner::value>("angle_deg", "deg", 30, 0, 90, "an angle kept in radians")
             .named("inner.value")
             .scaled(std::numbers::pi / 180),
         params::integer<&Toy::count>("count", 4, 1, 8, "a count"),
         params::boolean<&Toy::on>("on", true, "a switch"),
         params::enumeration<&Toy::colour>(
             "colour", "green", std::vector<std::pair<std::string, Colour>>{{"blue", Colour::Blue}, {"green", Colour::Green}},
             "a colour (red is not a case choice)"),
         params::text<&Toy::label>("label", "y", "a label"),
         params::real_list<&Toy::ratios>("ratios", "-", {0.2, 0.3}, 0, 1, 1, 3, "ratios")}};
    return d;
  }
};

struct ToyError : params::FieldError {
  ToyError(const std::string& field, double value, const std::string& allowed, const std::string& detail,
           std::string key, std::optional<params::Range> range)
      : params::FieldError("toy: " + field + " " + allowed, field, value, allowed, detail, std::move(key), range) {}
};

/// The error check() throws for t (or an empty optional when t passes).
std::optional<ToyError> check_error(const Toy& t) {
  try {
    params::check<ToyError>(t, Toy::descriptor(), "toy.");
  } catch (const ToyError& e) {
    return e;
  }
  return std::nullopt;
}

/// Every field of the struct at its default reads back its default (scaled members exactly
/// def × scale), and the defaults pass the struct's own checks.
template <class S>
void check_round_trip(const params::Descriptor<S>& d) {
  const S s = params::defaults(d);
  std::set<std::string> keys;
  for (const params::Field<S>& f : d.fields) {
    INFO(f.key);
    CHECK(keys.insert(f.key).second);  // keys are unique within a table
    switch (f.kind) {
      case params::Kind::Real: CHECK(f.get(s) == f.def * f.scale); break;
      case params::Kind::Int:
      case params::Kind::Bool:
      case params::Kind::Enum: CHECK(f.get(s) == f.def); break;
      case params::Kind::Text: CHECK(f.get_text(s) == f.def_text); break;
      case params::Kind::RealList: CHECK(f.get_list(s) == f.def_list); break;
    }
    if (f.kind == params::Kind::Real || f.kind == params::Kind::Int) CHECK(f.range.contains(f.def));
  }
}

/// Every described default equals the member's initializer in S{}.
template <class S>
void check_member_defaults(const params::Descriptor<S>& d) {
  const S s{};
  for (const params::Field<S>& f : d.fields) {
    INFO(f.key);
    if (f.get) CHECK(f.get(s) == f.def * (f.kind == params::Kind::Real ? f.scale : 1.0));
  }
}

}  // namespace

TEST_CASE("descriptor: a range violation carries the field, the key and the range as data", "[params]") {
  Toy t = params::defaults(Toy::descriptor());
  CHECK(!check_error(t));
  t.length_m = 0.0;  // (0, 10]: the open end
  auto e = check_error(t);
  REQUIRE(e);
  CHECK(e->field() == "toy.length_m");
  CHECK(e->key() == "length_m");
  CHECK(e->value() == 0.0);
  REQUIRE(e->range());
  CHECK(e->range()->lo == 0.0);
  CHECK(e->range()->lo_open);
  CHECK(e->range()->hi == 10.0);
  CHECK(e->allowed() == "(0, 10]");

  t = params::defaults(Toy::descriptor());
  t.count = 9;
  e = check_error(t);
  REQUIRE(e);
  CHECK(e->field() == "toy.count");
  CHECK(e->allowed() == "[1, 8]");

  // A scaled field is checked in member units: the bound itself is allowed, just above it not.
  t = params::defaults(Toy::descriptor());
  t.inner.value = 90 * std::numbers::pi / 180;
  CHECK(!check_error(t));
  t.inner.value = std::nextafter(t.inner.value, 10.0);
  e = check_error(t);
  REQUIRE(e);
  CHECK(e->field() == "toy.inner.value");
  CHECK(e->key() == "angle_deg");

  t = params::defaults(Toy::descriptor());
  t.colour = Colour::Red;  // an enumerator without a case name
  e = check_error(t);
  REQUIRE(e);
  CHECK(e->allowed() == "one of: blue, green");
  t.colour = Colour::Blue;
  t.ratios = {0.5, 1.5};
  e = check_error(t);
  REQUIRE(e);
  CHECK(e->value() == 1.5);
  t.ratios.assign(4, 0.5);
  e = check_error(t);
  REQUIRE(e);
  CHECK(e->allowed() == "1 to 3 items");
  t.ratios = {0.5};
  t.length_m = std::nan("");
  CHECK(check_error(t));  // NaN is never in range
}

TEST_CASE("descriptor: library validate() reports the described field and range", "[params][dem][drillstring]") {
  dem::LinearContactParams c;
  c.modulus_Pa = -1.0;
  try {
    c.validate();
    FAIL("accepted a negative contact modulus");
  } catch (const dem::ParameterError& e) {
    CHECK(e.field() == "contact.modulus_Pa");
    CHECK(e.key() == "contact_modulus_Pa");
    REQUIRE(e.range());
    CHECK(e.range()->lo == 0.0);
    CHECK(e.range()->hi == 1e13);
    CHECK(std::string(e.what()) == "dem: field 'contact.modulus_Pa' = -1 is out of range: allowed (0, 10000000000000]");
  }
  // The prefix a caller passes names the field (a wall law, a cutter law, ...).
  c.modulus_Pa = 62e9;
  c.friction = 11.0;
  try {
    c.validate("cutter_law.");
    FAIL("accepted friction 11");
  } catch (const dem::ParameterError& e) {
    CHECK(e.field() == "cutter_law.friction");
    CHECK(e.key() == "friction");
  }
  // Degrees in the case, radians in the struct: the range is the case's, scaled.
  dem::RollingParams r;
  r.model = dem::RollingParams::Model::Tergeist;
  r.free_rolling_angle_rad = dem::Distribution::normal(91.0 * std::numbers::pi / 180.0, 0.0);
  try {
    r.validate();
    FAIL("accepted alpha_f = 91 deg");
  } catch (const dem::ParameterError& e) {
    CHECK(e.field() == "rolling.free_rolling_angle_rad.mean");
    CHECK(e.key() == "free_rolling_angle_deg");
    REQUIRE(e.range());
    CHECK(e.range()->hi == Approx(std::numbers::pi / 2).epsilon(1e-15));
  }
  ds::Bit b;
  b.blades = 21;
  ds::StringParams p;
  p.sections.push_back(ds::Section{"pipe", 100, 0.127, 0.1086});
  p.bit = b;
  try {
    ds::validate(p);
    FAIL("accepted 21 blades");
  } catch (const ds::ParameterError& e) {
    CHECK(e.field() == "bit.blades");
    CHECK(e.key() == "blades");
    CHECK(e.allowed() == "[1, 20]");
  }
  p.bit = ds::Bit{};
  p.sections[0].length_m = 3e4;
  CHECK_THROWS_AS(ds::validate(p), std::invalid_argument);  // a ds::ParameterError is one
}

TEST_CASE("descriptor: defaults round-trip through the members", "[params]") {
  check_round_trip(Toy::descriptor());
  const Toy t = params::defaults(Toy::descriptor());
  CHECK(t.inner.value == 30 * (std::numbers::pi / 180));
  CHECK(t.colour == Colour::Green);
  check_round_trip(dem::LinearContactParams::descriptor());
  check_round_trip(dem::ElastoplasticParams::descriptor());
  check_round_trip(dem::RollingParams::descriptor());
  check_round_trip(dem::DampingParams::descriptor());
  check_round_trip(dem::BondParams::descriptor());
  check_round_trip(dem::CuttingRateModel::descriptor());
  check_round_trip(dem::SpecimenParams::descriptor());
  check_round_trip(dem::SimulationParams::descriptor());
  check_round_trip(dem::ServoGains::descriptor());
  check_round_trip(dem::SteadyWindowParams::descriptor());
  check_round_trip(dem::FieldGridParams::descriptor());
  check_round_trip(dem::CuttingsRemovalParams::descriptor());
  check_round_trip(dem::ConveyorParams::descriptor());
  check_round_trip(ds::Section::descriptor());
  check_round_trip(ds::StringParams::descriptor());
  check_round_trip(ds::TopDrive::descriptor());
  check_round_trip(ds::Axial::descriptor());
  check_round_trip(ds::Bit::descriptor());
  check_round_trip(ds::Damping::descriptor());
  check_round_trip(ds::CuttingFrictionParams::descriptor());
  // The cut's sub-structs take the case defaults from their member initializers (one place).
  check_member_defaults(dem::ServoGains::descriptor());
  check_member_defaults(dem::SteadyWindowParams::descriptor());
  check_member_defaults(dem::FieldGridParams::descriptor());
  check_member_defaults(dem::CuttingsRemovalParams::descriptor());
  check_member_defaults(dem::ConveyorParams::descriptor());
  // The case defaults are valid parameters of the engine.
  dem::ContactModel m;
  m.linear = params::defaults(dem::LinearContactParams::descriptor());
  m.elastoplastic = params::defaults(dem::ElastoplasticParams::descriptor());
  m.rolling = params::defaults(dem::RollingParams::descriptor());
  m.damping = params::defaults(dem::DampingParams::descriptor());
  m.bond = params::defaults(dem::BondParams::descriptor());
  CHECK_NOTHROW(m.validate());
  // The damping ratio is one case field for both dashpots; the finish step makes a spread of 0 a
  // constant distribution (no draws).
  CHECK(m.damping.shear_ratio == m.damping.normal_ratio);
  dem::BondParams b = m.bond;
  b.tensile_strength_Pa.spread = 0.0;
  dem::BondParams::descriptor().finish(b);
  CHECK(b.tensile_strength_Pa.kind == dem::Distribution::Kind::Constant);
  CHECK(b.shear_strength_Pa.kind == dem::Distribution::Kind::Normal);
}

TEST_CASE("descriptor: enum names parse; an unknown name is refused naming the allowed ones", "[params][dem]") {
  CHECK(dem::parse_rate_model("none") == dem::RateModel::None);
  CHECK(dem::parse_rate_model("C") == dem::RateModel::BondStrength);
  CHECK(dem::parse_rate_model("D") == dem::RateModel::YieldOverlap);
  for (dem::RateModel m : {dem::RateModel::None, dem::RateModel::BondStrength, dem::RateModel::YieldOverlap})
    CHECK(dem::parse_rate_model(dem::rate_model_name(m)) == m);
  try {
    (void)dem::parse_rate_model("E");
    FAIL("accepted rate model E");
  } catch (const dem::ParameterError& e) {
    CHECK(e.field() == "rate.kind");
    CHECK(e.key() == "rate_model");
    CHECK(e.allowed() == "one of: none, C, D");
    CHECK_THAT(e.what(), Catch::Contains("one of: none, C, D") && Catch::Contains("\"E\""));
  }
  const auto& f = *Toy::descriptor().find("colour");
  CHECK(params::parse_enum<Colour>(f, "blue") == Colour::Blue);
  CHECK(params::enum_name(f, static_cast<int>(Colour::Green)) == "green");
  CHECK(params::enum_name(f, static_cast<int>(Colour::Red)) == "?");
  CHECK_THROWS_WITH(params::parse_enum<Colour>(f, "red"), Catch::Contains("one of: blue, green"));
  const auto& roll = *dem::RollingParams::descriptor().find("rolling_model");
  CHECK(params::parse_enum<dem::RollingParams::Model>(roll, "linear") == dem::RollingParams::Model::Linear);
}
