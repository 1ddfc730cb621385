#pragma once
// A validated case: the TOML file parsed against the schema of its scene(s), with --set
// overrides applied and every default filled in. All validation errors are InputError.
#include "drillsim/app/schema.hpp"

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace drillsim::app {

/// Bad input: names the file, the field, the value and what is allowed. Exit code 2.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& msg) : std::runtime_error(msg), all_{msg} {}
  /// Several errors at once (a case checked to the end), in file order; what() joins them
  /// with newlines.
  explicit InputError(const std::vector<std::string>& msgs);
  const std::vector<std::string>& all() const { return all_; }

 private:
  std::vector<std::string> all_;
};

/// Build the standard message
/// "FILE: field 'bit.radius_m' = -0.1 is out of range: allowed (0, 1] [m] — bit radius"
/// (value and detail are left out when empty). FILE is "--set" for command-line overrides.
std::string input_message(const std::string& file, const std::string& field,
                          const std::string& value, const std::string& allowed,
                          const std::string& detail = {});

/// One table of a case with defaults filled in; getters throw std::logic_error on a name that
/// is not in the schema (a programming error, not an input error).
class CaseTable {
 public:
  CaseTable() = default;
  CaseTable(std::string path, std::string file, std::map<std::string, Value> values)
      : values_(std::move(values)), path_(std::move(path)), file_(std::move(file)) {}
  double real(const std::string& name) const;
  long integer(const std::string& name) const;
  bool boolean(const std::string& name) const;
  const std::string& str(const std::string& name) const;
  const std::vector<double>& list(const std::string& name) const;
  /// True when the user wrote the key (file or --set) rather than taking the default.
  bool given(const std::string& name) const;
  const std::string& path() const { return path_; }  ///< "bit" or "string.section[2]"
  /// InputError naming this table's field (for cross-field checks in the scene layer), e.g.
  /// t.fail("id_m", "< od_m = 0.127 [m]", "inner diameter") gives
  /// "FILE: field 'string.section[1].id_m' = 0.13 is out of range: allowed < od_m = 0.127 [m]
  /// — inner diameter". Names "--set" as the source when the value came from an override.
  [[noreturn]] void fail(const std::string& name, const std::string& allowed,
                         const std::string& detail = {}) const;

  std::map<std::string, Value> values_;
  std::vector<std::string> given_;
  std::vector<std::string> overridden_;  ///< the given_ names that came from --set
  /// File a given name came from when it is not the table's file (a rock file's [rock] merged
  /// with the case's own fields: those name the case file).
  std::map<std::string, std::string> source_;

 private:
  std::string path_, file_;
};

class Case {
 public:
  const std::string& file() const { return file_; }
  const std::string& text() const { return text_; }      ///< case file text as read
  const std::string& overrides_text() const { return overrides_; }  ///< the --set lines
  const std::vector<std::string>& scenes() const { return scenes_; }
  const std::string& title() const { return title_; }
  const CaseTable& table(const std::string& path) const;  ///< non-array table
  const std::vector<CaseTable>& array(const std::string& path) const;  ///< array of tables
  /// The run's output directory (--out, or the default out/<case name>), set by the command
  /// line before the scenes validate the case: outputs a scene names relative to it (maps,
  /// caches) resolve inside it. "" when the case was loaded outside the command line.
  const std::string& out_dir() const { return out_dir_; }
  /// Resolve p against out_dir() unless absolute (docs/FILE_SAFETY.md).
  std::string output_path(const std::string& p) const;
  /// Absolute, normalised paths of the files the run reads (the case file and what scenes
  /// register); a run refuses to write any of them.
  const std::vector<std::string>& inputs() const { return inputs_; }
  void add_input(const std::string& path) const;
  /// InputError when path (to be written) is one of inputs(); who names the field.
  void check_not_input(const std::string& path, const std::string& who) const;

  // Filled by load_case.
  std::string file_, text_, overrides_, title_, out_dir_;
  mutable std::vector<std::string> inputs_;
  std::vector<std::string> scenes_;
  std::map<std::string, CaseTable> tables_;
  std::map<std::string, std::vector<CaseTable>> arrays_;
};

/// The case as the scenes see it, as TOML: scene, title, then every table the scenes read in
/// schema order with every field (the defaults marked "# default", --set values
/// "# --set"). Loading the text again gives the same case.
std::string resolved_case_toml(const Case& c, const SchemaRegistry& reg = registry());

/// Parse and validate. overrides are "key=value" with dotted keys ("bit.radius_m=0.1",
/// "string.section.2.length_m=300" (0-based item index; the item must exist),
/// "scene=string_time"); values are parsed as TOML values, and a value that is not valid TOML
/// is taken as a string ("solver.method=adams").
/// Errors: TOML syntax (with line/column), unknown keys (naming the closest valid key), wrong
/// types, values out of range, array sizes, unknown scene names. Every key of the file is
/// checked: an InputError lists all errors found, in file order (then those of --set).
Case load_case(const std::string& path, const std::vector<std::string>& overrides,
               const SchemaRegistry& reg = registry());
Case load_case_text(const std::string& text, const std::string& name,
                    const std::vector<std::string>& overrides,
                    const SchemaRegistry& reg = registry());

}  // namespace drillsim::app
