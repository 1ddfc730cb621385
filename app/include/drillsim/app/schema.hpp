#pragma once
// Typed case-file schema: every field has a unit, a default, an allowed range and a one-line doc.
// Tables are shared between scenes ("bit", "top_drive", ...); a scene names the tables it reads,
// and keys outside those tables are rejected. docs/CASES.md is generated from this registry.
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace drillsim::app {

enum class Kind { Real, Int, Bool, String, RealList };

using Value = std::variant<double, long, bool, std::string, std::vector<double>>;

struct Field {
  std::string name;   ///< key inside its table, with the unit in the name where it has one
  Kind kind = Kind::Real;
  std::string unit;   ///< SI unit ("m", "rad/s", "-" for dimensionless, "" for strings/bools)
  std::string doc;    ///< one line
  Value def;          ///< default (always present)
  double lo = -std::numeric_limits<double>::infinity();  ///< allowed range (Real, Int, list items)
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;  ///< true: value must be > lo (else >= lo)
  bool hi_open = false;
  std::vector<std::string> choices;  ///< String: allowed values (empty = any)
  std::size_t min_len = 0, max_len = std::numeric_limits<std::size_t>::max();  ///< RealList

  std::string range_text() const;  ///< e.g. "(0, inf)", "[0, 1]", "one of: bdf, adams"
};

// Field builders for readable schema definitions.
Field real(std::string name, std::string unit, double def, double lo, double hi, std::string doc,
           bool lo_open = false, bool hi_open = false);
Field integer(std::string name, long def, long lo, long hi, std::string doc);
Field boolean(std::string name, bool def, std::string doc);
Field choice(std::string name, std::string def, std::vector<std::string> choices, std::string doc);
Field text(std::string name, std::string def, std::string doc);
Field real_list(std::string name, std::string unit, std::vector<double> def, double lo, double hi,
                std::size_t min_len, std::size_t max_len, std::string doc);

struct Table {
  std::string path;  ///< dotted TOML path: "bit", "string.section"
  std::string doc;
  bool array = false;                 ///< array of tables ([[string.section]])
  std::size_t min_items = 0, max_items = std::numeric_limits<std::size_t>::max();
  std::vector<Field> fields;
};

struct SceneSchema {
  std::string name;  ///< value of the top-level `scene` key
  std::string doc;
  std::vector<std::string> tables;  ///< table paths the scene reads
};

/// Registration checks the definitions (non-empty names, unique field names, defaults of the
/// right kind and inside their allowed range) and throws std::logic_error on a broken schema.
/// Registering a table path or scene name again replaces the earlier definition in place, so
/// register_all_scenes() may safely run more than once.
class SchemaRegistry {
 public:
  void add_table(Table t);
  void add_scene(SceneSchema s);
  const Table* table(const std::string& path) const;
  const SceneSchema* scene(const std::string& name) const;
  const std::vector<SceneSchema>& scenes() const { return scenes_; }
  const std::vector<Table>& tables() const { return tables_; }
  /// Markdown reference of every scene and table (the content of docs/CASES.md).
  std::string markdown() const;

 private:
  std::vector<Table> tables_;
  std::vector<SceneSchema> scenes_;
};

/// The registry of all scenes; filled by register_all_scenes() in the scene layer.
SchemaRegistry& registry();

// Formatting helpers shared by messages and the markdown reference.
/// Shortest round-trip text of a number; integral values without exponent ("100000", "0.1",
/// "1e-09", "inf", "nan").
std::string format_number(double v);
/// A value as it would be written in TOML: 0.1, 3, true, "bdf", [1, 2].
std::string format_value(const Value& v);
/// The same for messages: lists show their first kBriefItems items and the count, strings
/// their first kBriefChars characters (a pasted array of millions of items must not become a
/// 50 MB error line). Exact text (fingerprints, the reference) uses format_value.
inline constexpr std::size_t kBriefItems = 8, kBriefChars = 200;
std::string format_value_brief(const Value& v);
/// A message cut to max_chars with a note of how long it was (the last line of defence
/// against echoing huge input: cli_main applies it to every error it prints).
std::string truncate_message(const std::string& msg, std::size_t max_chars = 4000);
/// "real", "integer", "boolean", "string", "real list".
std::string kind_name(Kind k);
/// True when x lies in the field's numeric range (Real, Int and RealList items; NaN never).
bool in_range(const Field& f, double x);

}  // namespace drillsim::app
