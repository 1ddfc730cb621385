// Schema and case loading against a registry built here (independent of the real scenes).
#include "drillsim/app/case.hpp"
#include "drillsim/app/schema.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <string>

using namespace drillsim::app;
using Catch::Matchers::Contains;

namespace {

SchemaRegistry make_registry() {
  SchemaRegistry reg;
  reg.add_table({"bit", "drill bit", false, 0, 0,
                 {real("radius_m", "m", 0.1, 0.0, 1.0, "bit radius", true, false),
                  real("wob_N", "N", 1e5, 0.0, 1e7, "weight on bit"),
                  integer("blades", 5, 1, 12, "number of blades"),
                  boolean("sharp", true, "new bit"),
                  choice("type", "pdc", {"pdc", "roller"}, "bit type"),
                  real_list("cutter_angles_rad", "rad", {0.1, 0.2}, -1.0, 1.0, 1, 4,
                            "cutter back-rake angles")}});
  Table string_t{"string", "drill string", false, 0, 0, {text("name", "main", "label")}};
  reg.add_table(string_t);
  Table section{"string.section", "one drill-string section", true, 1, 3,
                {real("length_m", "m", 100.0, 0.0, 1e4, "section length", true),
                 real("od_m", "m", 0.127, 0.0, 1.0, "outer diameter", true),
                 real("id_m", "m", 0.1, 0.0, 1.0, "inner diameter", true)}};
  reg.add_table(section);
  reg.add_table({"solver", "time integration", false, 0, 0,
                 {choice("method", "bdf", {"bdf", "adams"}, "integration method"),
                  real("rtol", "-", 1e-6, 0.0, 1.0, "relative tolerance", true, true)}});
  reg.add_table({"top_drive", "top drive", false, 0, 0,
                 {real("speed_rad_s", "rad/s", 10.0, 0.0, 100.0, "speed")}});
  reg.add_scene({"demo", "a demo scene", {"bit", "string", "string.section", "solver"}});
  reg.add_scene({"spin", "spins the top drive", {"top_drive"}});
  return reg;
}

const std::string kMinimal =
    "scene = \"demo\"\n"
    "[[string.section]]\n"
    "length_m = 500\n";

Case load(const std::string& text, const std::vector<std::string>& sets = {}) {
  static const SchemaRegistry reg = make_registry();
  return load_case_text(text, "cases/x.toml", sets, reg);
}

/// The InputError message of loading text (fails the test when it loads).
std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    load(text, sets);
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL("expected an InputError for:\n" << text);
  return {};
}

}  // namespace

TEST_CASE("range_text shows open and closed ends", "[app]") {
  CHECK(real("a", "m", 0.5, 0.0, 1.0, "", true, false).range_text() == "(0, 1]");
  CHECK(real("a", "m", 0.5, 0.0, 1.0, "").range_text() == "[0, 1]");
  CHECK(real("a", "m", 1.0, 0.0, INFINITY, "", true).range_text() == "(0, inf)");
  CHECK(real("a", "m", 1.0, 1e-9, 0.5, "", false, true).range_text() == "[1e-09, 0.5)");
  CHECK(integer("n", 3, 1, 12, "").range_text() == "[1, 12]");
  CHECK(choice("c", "x", {"x", "y"}, "").range_text() == "one of: x, y");
  CHECK(boolean("b", true, "").range_text() == "true or false");
  CHECK(real_list("l", "m", {1.0}, 0.0, 2.0, 1, 4, "").range_text() ==
        "1 to 4 numbers, each in [0, 2]");
  CHECK(format_number(1e5) == "100000");
  CHECK(format_number(0.1) == "0.1");
  CHECK(format_value(Value{std::string("bdf")}) == "\"bdf\"");
}

TEST_CASE("registration rejects broken schemas", "[app]") {
  SchemaRegistry reg;
  CHECK_THROWS_AS(reg.add_table({"bad", "", false, 0, 0,
                                 {real("x_m", "m", -1.0, 0.0, 1.0, "default out of range")}}),
                  std::logic_error);
  CHECK_THROWS_AS(reg.add_table({"dup", "", false, 0, 0,
                                 {boolean("a", true, ""), boolean("a", false, "")}}),
                  std::logic_error);
  CHECK_THROWS_AS(reg.add_table({"c", "", false, 0, 0, {choice("m", "z", {"x", "y"}, "")}}),
                  std::logic_error);
  // Re-registering replaces in place.
  reg.add_table({"t", "one", false, 0, 0, {}});
  reg.add_table({"t", "two", false, 0, 0, {}});
  REQUIRE(reg.tables().size() == 1);
  CHECK(reg.table("t")->doc == "two");
}

TEST_CASE("defaults are filled for every table the scene reads", "[app]") {
  const Case c = load(kMinimal);
  REQUIRE(c.scenes() == std::vector<std::string>{"demo"});
  CHECK(c.table("bit").real("radius_m") == 0.1);
  CHECK(c.table("bit").integer("blades") == 5);
  CHECK(c.table("bit").boolean("sharp"));
  CHECK(c.table("bit").str("type") == "pdc");
  CHECK(c.table("bit").list("cutter_angles_rad") == std::vector<double>{0.1, 0.2});
  CHECK_FALSE(c.table("bit").given("radius_m"));
  CHECK(c.table("solver").str("method") == "bdf");
  CHECK(c.table("string").str("name") == "main");
  REQUIRE(c.array("string.section").size() == 1);
  const CaseTable& s0 = c.array("string.section")[0];
  CHECK(s0.real("length_m") == 500.0);
  CHECK(s0.given("length_m"));
  CHECK_FALSE(s0.given("od_m"));
  CHECK(s0.real("od_m") == 0.127);
  CHECK(s0.path() == "string.section[0]");
  CHECK(c.text() == kMinimal);
  CHECK(c.file() == "cases/x.toml");
  // Tables of other scenes are not part of the case; wrong getters are programming errors.
  CHECK_THROWS_AS(c.table("top_drive"), std::logic_error);
  CHECK_THROWS_AS(c.table("bit").real("blades"), std::logic_error);
  CHECK_THROWS_AS(c.table("bit").real("nope"), std::logic_error);
}

TEST_CASE("values of every kind are read", "[app]") {
  const Case c = load(
      "scene = \"demo\"\n"
      "title = \"t1\"\n"
      "[bit]\n"
      "radius_m = 1\n"  // integer accepted for a real; closed upper end
      "wob_N = 2e5\n"
      "blades = 7\n"
      "sharp = false\n"
      "type = \"roller\"\n"
      "cutter_angles_rad = [0, -0.5, 1]\n"
      "[string]\n"
      "name = \"lower\"\n"
      "[[string.section]]\n"
      "length_m = 1\n"
      "[[string.section]]\n"
      "od_m = 0.2\n"
      "[solver]\n"
      "method = \"adams\"\n");
  const CaseTable& bit = c.table("bit");
  CHECK(c.title() == "t1");
  CHECK(bit.real("radius_m") == 1.0);
  CHECK(bit.real("wob_N") == 2e5);
  CHECK(bit.integer("blades") == 7);
  CHECK_FALSE(bit.boolean("sharp"));
  CHECK(bit.str("type") == "roller");
  CHECK(bit.list("cutter_angles_rad") == std::vector<double>{0.0, -0.5, 1.0});
  CHECK(c.table("string").str("name") == "lower");
  REQUIRE(c.array("string.section").size() == 2);
  CHECK(c.array("string.section")[1].real("od_m") == 0.2);
  CHECK(c.array("string.section")[1].real("length_m") == 100.0);
  CHECK(c.table("solver").str("method") == "adams");
}

TEST_CASE("several scenes read the union of their tables", "[app]") {
  const Case c = load("scene = [\"demo\", \"spin\"]\n[[string.section]]\n[top_drive]\n"
                      "speed_rad_s = 3\n");
  CHECK(c.scenes() == std::vector<std::string>{"demo", "spin"});
  CHECK(c.table("top_drive").real("speed_rad_s") == 3.0);
  CHECK(c.table("bit").real("radius_m") == 0.1);
}

TEST_CASE("out-of-range values name file, field, value and range", "[app]") {
  // Open lower end: 0 is not allowed.
  CHECK(error_of(kMinimal + "[bit]\nradius_m = 0\n") ==
        "cases/x.toml: field 'bit.radius_m' = 0 is out of range: allowed (0, 1] [m] — bit radius");
  CHECK_THAT(error_of(kMinimal + "[bit]\nradius_m = -0.1\n"),
             Contains("field 'bit.radius_m' = -0.1 is out of range: allowed (0, 1] [m]"));
  CHECK_THAT(error_of(kMinimal + "[bit]\nradius_m = 1.5\n"), Contains("= 1.5 is out of range"));
  // Open upper end.
  CHECK_THAT(error_of(kMinimal + "[solver]\nrtol = 1.0\n"),
             Contains("field 'solver.rtol' = 1 is out of range: allowed (0, 1)"));
  // Int range.
  CHECK_THAT(error_of(kMinimal + "[bit]\nblades = 13\n"),
             Contains("field 'bit.blades' = 13 is out of range: allowed [1, 12]"));
  // Inside an array of tables, the item is named.
  CHECK_THAT(error_of("scene = \"demo\"\n[[string.section]]\n[[string.section]]\nod_m = 2\n"),
             Contains("field 'string.section[1].od_m' = 2 is out of range: allowed (0, 1] [m]"));
}

TEST_CASE("NaN and infinity are never accepted", "[app]") {
  CHECK_THAT(error_of(kMinimal + "[bit]\nwob_N = nan\n"),
             Contains("field 'bit.wob_N' = nan is out of range: allowed a finite number"));
  CHECK_THAT(error_of(kMinimal + "[bit]\nwob_N = inf\n"), Contains("= inf is out of range"));
  CHECK_THAT(error_of(kMinimal + "[bit]\ncutter_angles_rad = [0, nan]\n"),
             Contains("field 'bit.cutter_angles_rad[1]' = nan"));
}

TEST_CASE("wrong types are reported with what was expected", "[app]") {
  CHECK_THAT(error_of(kMinimal + "[bit]\nradius_m = \"abc\"\n"),
             Contains("cases/x.toml: field 'bit.radius_m' (line 5): expected a real number [m], "
                      "got string \"abc\""));
  CHECK_THAT(error_of(kMinimal + "[bit]\nblades = 2.5\n"),
             Contains("field 'bit.blades' (line 5): expected an integer, got float 2.5"));
  CHECK_THAT(error_of(kMinimal + "[bit]\nsharp = 1\n"),
             Contains("expected a boolean (true or false), got integer 1"));
  CHECK_THAT(error_of(kMinimal + "[bit]\ncutter_angles_rad = 3\n"),
             Contains("expected an array of real numbers [rad], got integer 3"));
  CHECK_THAT(error_of(kMinimal + "[bit]\ncutter_angles_rad = [1, \"x\"]\n"),
             Contains("got item 1 = string \"x\""));
  CHECK_THAT(error_of("scene = \"demo\"\nbit = 3\n[[string.section]]\n"),
             Contains("'bit' (line 2) must be a table (written [bit]), got integer 3"));
  CHECK_THAT(error_of("scene = \"demo\"\n[string.section]\nlength_m = 1\n"),
             Contains("'string.section' (line 2) must be an array of tables (written "
                      "[[string.section]])"));
}

TEST_CASE("string choices and list lengths", "[app]") {
  CHECK_THAT(error_of(kMinimal + "[solver]\nmethod = \"rk4\"\n"),
             Contains("field 'solver.method' = \"rk4\" is not a valid choice: allowed one of: "
                      "bdf, adams — integration method"));
  CHECK_THAT(error_of(kMinimal + "[bit]\ncutter_angles_rad = []\n"),
             Contains("field 'bit.cutter_angles_rad' = [] (0 items) is out of range: allowed 1 "
                      "to 4 numbers, each in [-1, 1] [rad]"));
  CHECK_THAT(error_of(kMinimal + "[bit]\ncutter_angles_rad = [0, 0, 0, 0, 0]\n"),
             Contains("(5 items) is out of range"));
  CHECK_THAT(error_of(kMinimal + "[bit]\ncutter_angles_rad = [0, 2]\n"),
             Contains("field 'bit.cutter_angles_rad[1]' = 2 is out of range: allowed 1 to 4 "
                      "numbers, each in [-1, 1] [rad]"));
}

TEST_CASE("array-of-tables item counts are checked", "[app]") {
  CHECK_THAT(error_of("scene = \"demo\"\n"),
             Contains("cases/x.toml: 'string.section' has 0 items ([[string.section]]): allowed "
                      "1 to 3 items"));
  std::string four = "scene = \"demo\"\n";
  for (int i = 0; i < 4; ++i) four += "[[string.section]]\n";
  CHECK_THAT(error_of(four), Contains("'string.section' has 4 items"));
}

TEST_CASE("unknown keys name the closest valid key", "[app]") {
  CHECK(error_of(kMinimal + "[bit]\nraduis_m = 0.1\n") ==
        "cases/x.toml: unknown key 'bit.raduis_m' (line 5): did you mean 'bit.radius_m'?");
  CHECK_THAT(error_of(kMinimal + "[bti]\nradius_m = 0.1\n"),
             Contains("unknown key 'bti' (line 4): did you mean 'bit'?"));
  CHECK_THAT(error_of("scene = \"demo\"\n[[string.section]]\nlenght_m = 3\n"),
             Contains("unknown key 'string.section[0].lenght_m' (line 3): did you mean "
                      "'string.section[0].length_m'?"));
  CHECK_THAT(error_of(kMinimal + "[bit]\nzzzzzzzzzzzz = 1\n"),
             Contains("unknown key 'bit.zzzzzzzzzzzz' (line 5); valid keys here: 'bit.radius_m'"));
  CHECK_THAT(error_of("scene = \"demo\"\ntitel = \"x\"\n[[string.section]]\n"),
             Contains("unknown key 'titel' (line 2): did you mean 'title'?"));
  // A registered table that the selected scene does not read.
  CHECK_THAT(error_of(kMinimal + "[top_drive]\nspeed_rad_s = 1\n"),
             Contains("unknown key 'top_drive' (line 4): table [top_drive] is not read by scene "
                      "demo"));
}

TEST_CASE("scene key problems", "[app]") {
  CHECK_THAT(error_of("[bit]\n"), Contains("cases/x.toml: missing key 'scene'"));
  CHECK_THAT(error_of("scene = \"dem\"\n"),
             Contains("unknown scene 'dem' (line 1): did you mean 'demo'? (available: demo, spin)"));
  CHECK_THAT(error_of("scene = 3\n"), Contains("expected a scene name or an array of scene names"));
  CHECK_THAT(error_of("scene = [\"spin\", \"spin\"]\n"), Contains("listed twice"));
}

TEST_CASE("TOML syntax errors give line and column", "[app]") {
  const std::string msg = error_of("scene = \"demo\"\n[bit]\nradius_m = = 3\n");
  CHECK_THAT(msg, Contains("cases/x.toml:3:"));
  CHECK_THAT(msg, Contains("TOML syntax error"));
  CHECK_THAT(error_of("scene = \"demo\"\n[bit\n"), Contains("cases/x.toml:2:"));
}

TEST_CASE("overrides (--set) change scalars, array items and the scene", "[app]") {
  const Case c = load(kMinimal, {"bit.radius_m=0.2", "solver.method=adams",
                                 "string.section.0.length_m=300", "bit.type = \"roller\"",
                                 "bit.cutter_angles_rad=[0.5]", "title=from set"});
  CHECK(c.table("bit").real("radius_m") == 0.2);
  CHECK(c.table("bit").given("radius_m"));
  CHECK(c.table("solver").str("method") == "adams");  // bare word taken as a string
  CHECK(c.table("bit").str("type") == "roller");
  CHECK(c.table("bit").list("cutter_angles_rad") == std::vector<double>{0.5});
  CHECK(c.array("string.section")[0].real("length_m") == 300.0);
  CHECK(c.title() == "from set");
  CHECK_THAT(c.overrides_text(), Contains("bit.radius_m=0.2\n"));
  CHECK_THAT(c.overrides_text(), Contains("string.section.0.length_m=300\n"));
  CHECK(c.text() == kMinimal);  // the file text is kept as read

  const Case s = load("scene = \"demo\"\n", {"scene=spin"});
  CHECK(s.scenes() == std::vector<std::string>{"spin"});
}

TEST_CASE("override (--set) errors name --set as the source", "[app]") {
  CHECK(error_of(kMinimal, {"bit.radius_m=-0.1"}) ==
        "--set: field 'bit.radius_m' = -0.1 is out of range: allowed (0, 1] [m] — bit radius");
  CHECK(error_of(kMinimal, {"bit.raduis_m=0.1"}) ==
        "--set: unknown key 'bit.raduis_m': did you mean 'bit.radius_m'?");
  CHECK_THAT(error_of(kMinimal, {"bti.radius_m=0.1"}),
             Contains("--set: unknown key 'bti': did you mean 'bit'?"));
  CHECK_THAT(error_of(kMinimal, {"bit.blades=2.5"}),
             Contains("--set: field 'bit.blades': expected an integer, got float 2.5"));
  CHECK_THAT(error_of(kMinimal, {"bit.radius_m=abc"}),
             Contains("--set: field 'bit.radius_m': expected a real number [m], got string "
                      "\"abc\""));
  CHECK_THAT(error_of(kMinimal, {"string.section.1.length_m=3"}),
             Contains("item 1 of 'string.section' does not exist: cases/x.toml has 1 "
                      "[[string.section]] item (indices 0 to 0)"));
  CHECK_THAT(error_of(kMinimal, {"string.section.x.length_m=3"}),
             Contains("'x' is not an item index of 'string.section'"));
  CHECK_THAT(error_of(kMinimal, {"string.section.length_m=3"}),
             Contains("is an array of tables: name an item by its 0-based index, e.g. "
                      "string.section.0.length_m"));
  CHECK_THAT(error_of(kMinimal, {"bit.radius_m"}), Contains("expected key=value"));
  CHECK_THAT(error_of(kMinimal, {"scene=nope"}), Contains("--set: unknown scene 'nope'"));
  // A valid table of another scene: accepted by the parser, rejected for this scene.
  CHECK_THAT(error_of(kMinimal, {"top_drive.speed_rad_s=1"}),
             Contains("--set: unknown key 'top_drive': table [top_drive] is not read by scene "
                      "demo"));
  CHECK_THAT(error_of(kMinimal, {"bit.radius_m=nan"}), Contains("--set: field 'bit.radius_m' = nan"));
}

TEST_CASE("CaseTable::fail names the field and its value", "[app]") {
  const Case c = load(kMinimal + "[bit]\nradius_m = 0.3\n", {"bit.wob_N=5"});
  const CaseTable& bit = c.table("bit");
  try {
    bit.fail("radius_m", "< 0.25 [m] for this bit type", "bit radius");
    FAIL("fail() must throw");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()) ==
          "cases/x.toml: field 'bit.radius_m' = 0.3 is out of range: allowed < 0.25 [m] for this "
          "bit type — bit radius");
  }
  try {
    bit.fail("wob_N", "> 10");
    FAIL("fail() must throw");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()) == "--set: field 'bit.wob_N' = 5 is out of range: allowed > 10");
  }
  CHECK_THROWS_AS(bit.fail("nope", ""), std::logic_error);
}

TEST_CASE("load_case reports unreadable files", "[app]") {
  try {
    load_case("/nonexistent/dir/case.toml", {}, make_registry());
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    CHECK_THAT(std::string(e.what()),
               Contains("/nonexistent/dir/case.toml: cannot read case file"));
  }
}

TEST_CASE("markdown reference lists scenes and tables in registration order", "[app]") {
  const SchemaRegistry reg = make_registry();
  const std::string md = reg.markdown();
  CHECK_THAT(md, Contains("### `demo`"));
  CHECK_THAT(md, Contains("Tables: `[bit]`, `[string]`, `[[string.section]]`, `[solver]`"));
  CHECK_THAT(md, Contains("| key | type | unit | default | allowed | description |"));
  CHECK_THAT(md, Contains("| `radius_m` | real | m | `0.1` | (0, 1] | bit radius |"));
  CHECK_THAT(md, Contains("| `method` | string |  | `\"bdf\"` | one of: bdf, adams | "
                          "integration method |"));
  CHECK_THAT(md, Contains("### `[[string.section]]`"));
  CHECK_THAT(md, Contains("Array of tables: 1 to 3 items."));
  CHECK(md.find("### `demo`") < md.find("### `spin`"));
  CHECK(md.find("### `[bit]`") < md.find("### `[solver]`"));
  CHECK(md == make_registry().markdown());  // deterministic
}
