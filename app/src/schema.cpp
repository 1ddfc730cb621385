// Case-file schema: field builders, range texts, the registry and its markdown reference
// (docs/CASES.md is the output of SchemaRegistry::markdown(), printed by `drillsim schema`).
#include "drillsim/app/schema.hpp"
#include "drillsim/params/descriptor.hpp"
#include "drillsim/util/text.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

namespace drillsim::app {

// ---------------------------------------------------------------------------------------------
// Formatting

std::string format_number(double v) { return params::format_number(v); }

namespace {

std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default: out += c;
    }
  }
  return out + "\"";
}

using util::join;

std::string interval_text(double lo, double hi, bool lo_open, bool hi_open, bool integral) {
  return params::Range{lo, hi, lo_open, hi_open}.text(integral);
}

}  // namespace

std::string format_value(const Value& v) {
  struct Visitor {
    std::string operator()(double x) const { return format_number(x); }
    std::string operator()(long x) const { return std::to_string(x); }
    std::string operator()(bool x) const { return x ? "true" : "false"; }
    std::string operator()(const std::string& x) const { return quote(x); }
    std::string operator()(const std::vector<double>& x) const {
      std::vector<std::string> items;
      for (double d : x) items.push_back(format_number(d));
      std::string out = "[";
      out += join(items, ", ");
      out += ']';
      return out;
    }
  };
  return std::visit(Visitor{}, v);
}

std::string format_value_brief(const Value& v) {
  if (const auto* x = std::get_if<std::vector<double>>(&v); x && x->size() > kBriefItems) {
    std::vector<std::string> items;
    for (std::size_t i = 0; i < kBriefItems; ++i) items.push_back(format_number((*x)[i]));
    std::string out = "[";
    out += join(items, ", ");
    out += ", ... (" + std::to_string(x->size()) + " items)]";
    return out;
  }
  if (const auto* s = std::get_if<std::string>(&v); s && s->size() > kBriefChars)
    return quote(s->substr(0, kBriefChars)) + "... (" + std::to_string(s->size()) + " characters)";
  return format_value(v);
}

std::string truncate_message(const std::string& msg, std::size_t max_chars) {
  if (msg.size() <= max_chars) return msg;
  return msg.substr(0, max_chars) + " ... (message cut: " + std::to_string(msg.size()) + " characters)";
}

std::string kind_name(Kind k) {
  switch (k) {
    case Kind::Real: return "real";
    case Kind::Int: return "integer";
    case Kind::Bool: return "boolean";
    case Kind::String: return "string";
    case Kind::RealList: return "real list";
  }
  return "?";
}

bool in_range(const Field& f, double x) {
  if (std::isnan(x)) return false;
  if (f.lo_open ? !(x > f.lo) : !(x >= f.lo)) return false;
  if (f.hi_open ? !(x < f.hi) : !(x <= f.hi)) return false;
  return true;
}

std::string Field::range_text() const {
  switch (kind) {
    case Kind::Real: return interval_text(lo, hi, lo_open, hi_open, false);
    case Kind::Int: return interval_text(lo, hi, lo_open, hi_open, true);
    case Kind::Bool: return "true or false";
    case Kind::String: return choices.empty() ? "any string" : "one of: " + join(choices, ", ");
    case Kind::RealList: {
      std::string count;
      if (min_len == max_len) {
        count = std::to_string(min_len);
      } else if (max_len == std::numeric_limits<std::size_t>::max()) {
        count = "at least " + std::to_string(min_len);
      } else {
        count = std::to_string(min_len) + " to " + std::to_string(max_len);
      }
      return count + " numbers, each in " + interval_text(lo, hi, lo_open, hi_open, false);
    }
  }
  return {};
}

// ---------------------------------------------------------------------------------------------
// Builders

Field real(std::string name, std::string unit, double def, double lo, double hi, std::string doc,
           bool lo_open, bool hi_open) {
  Field f;
  f.name = std::move(name);
  f.kind = Kind::Real;
  f.unit = std::move(unit);
  f.doc = std::move(doc);
  f.def = def;
  f.lo = lo;
  f.hi = hi;
  f.lo_open = lo_open;
  f.hi_open = hi_open;
  return f;
}

Field integer(std::string name, long def, long lo, long hi, std::string doc) {
  Field f;
  f.name = std::move(name);
  f.kind = Kind::Int;
  f.unit.assign(1, '-');  // (not = "-": GCC 12 -Wrestrict false positive, PR 105329)
  f.doc = std::move(doc);
  f.def = def;
  f.lo = static_cast<double>(lo);
  f.hi = static_cast<double>(hi);
  return f;
}

Field boolean(std::string name, bool def, std::string doc) {
  Field f;
  f.name = std::move(name);
  f.kind = Kind::Bool;
  f.doc = std::move(doc);
  f.def = def;
  return f;
}

Field choice(std::string name, std::string def, std::vector<std::string> choices,
             std::string doc) {
  Field f;
  f.name = std::move(name);
  f.kind = Kind::String;
  f.doc = std::move(doc);
  f.def = std::move(def);
  f.choices = std::move(choices);
  return f;
}

Field text(std::string name, std::string def, std::string doc) {
  Field f;
  f.name = std::move(name);
  f.kind = Kind::String;
  f.doc = std::move(doc);
  f.def = std::move(def);
  return f;
}

Field real_list(std::string name, std::string unit, std::vector<double> def, double lo, double hi,
                std::size_t min_len, std::size_t max_len, std::string doc) {
  Field f;
  f.name = std::move(name);
  f.kind = Kind::RealList;
  f.unit = std::move(unit);
  f.doc = std::move(doc);
  f.def = std::move(def);
  f.lo = lo;
  f.hi = hi;
  f.min_len = min_len;
  f.max_len = max_len;
  return f;
}

// ---------------------------------------------------------------------------------------------
// Registry

namespace {

[[noreturn]] void schema_error(const std::string& msg) {
  throw std::logic_error("drillsim schema: " + msg);
}

bool valid_name(const std::string& s) {
  if (s.empty()) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
           c == '_' || c == '-';
  });
}

void check_default(const Table& t, const Field& f) {
  const std::string where = "default of '" + t.path + "." + f.name + "'";
  auto wrong = [&] { schema_error(where + " is not a " + kind_name(f.kind)); };
  switch (f.kind) {
    case Kind::Real: {
      const double* d = std::get_if<double>(&f.def);
      if (!d) wrong();
      if (!std::isfinite(*d) || !in_range(f, *d))
        schema_error(where + " = " + format_number(*d) + " is outside " + f.range_text());
      break;
    }
    case Kind::Int: {
      const long* l = std::get_if<long>(&f.def);
      if (!l) wrong();
      if (!in_range(f, static_cast<double>(*l)))
        schema_error(where + " = " + std::to_string(*l) + " is outside " + f.range_text());
      break;
    }
    case Kind::Bool:
      if (!std::holds_alternative<bool>(f.def)) wrong();
      break;
    case Kind::String: {
      const std::string* s = std::get_if<std::string>(&f.def);
      if (!s) wrong();
      if (!f.choices.empty() &&
          std::find(f.choices.begin(), f.choices.end(), *s) == f.choices.end())
        schema_error(where + " = " + format_value(*s) + " is not " + f.range_text());
      break;
    }
    case Kind::RealList: {
      const auto* v = std::get_if<std::vector<double>>(&f.def);
      if (!v) wrong();
      if (v->size() < f.min_len || v->size() > f.max_len)
        schema_error(where + " has " + std::to_string(v->size()) + " items: allowed " +
                     f.range_text());
      for (double d : *v)
        if (!std::isfinite(d) || !in_range(f, d))
          schema_error(where + " item " + format_number(d) + " is outside " + f.range_text());
      if (f.min_len > f.max_len) schema_error(where + ": min_len > max_len");
      break;
    }
  }
  if ((f.kind == Kind::Real || f.kind == Kind::Int || f.kind == Kind::RealList) &&
      (std::isnan(f.lo) || std::isnan(f.hi) || f.lo > f.hi))
    schema_error("range of '" + t.path + "." + f.name + "' is empty");
}

std::string md_cell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}

std::string table_heading(const Table& t) {
  return t.array ? "`[[" + t.path + "]]`" : "`[" + t.path + "]`";
}

}  // namespace

void SchemaRegistry::add_table(Table t) {
  if (t.path.empty()) schema_error("table with an empty path");
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = t.path.find('.', start);
    if (!valid_name(t.path.substr(start, dot == std::string::npos ? dot : dot - start)))
      schema_error("table path '" + t.path + "' must be dotted names of [A-Za-z0-9_-]");
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  if (t.array && t.min_items > t.max_items)
    schema_error("table '" + t.path + "': min_items > max_items");
  std::set<std::string> names;
  for (const Field& f : t.fields) {
    if (!valid_name(f.name))
      schema_error("table '" + t.path + "': field name '" + f.name +
                   "' must be a name of [A-Za-z0-9_-]");
    if (!names.insert(f.name).second)
      schema_error("table '" + t.path + "': field '" + f.name + "' defined twice");
    check_default(t, f);
  }
  for (Table& old : tables_) {
    if (old.path == t.path) {
      old = std::move(t);
      return;
    }
  }
  tables_.push_back(std::move(t));
}

void SchemaRegistry::add_scene(SceneSchema s) {
  if (!valid_name(s.name)) schema_error("scene name '" + s.name + "' must be a name of [A-Za-z0-9_-]");
  std::set<std::string> seen;
  for (const std::string& t : s.tables)
    if (!seen.insert(t).second)
      schema_error("scene '" + s.name + "' lists table '" + t + "' twice");
  for (SceneSchema& old : scenes_) {
    if (old.name == s.name) {
      old = std::move(s);
      return;
    }
  }
  scenes_.push_back(std::move(s));
}

const Table* SchemaRegistry::table(const std::string& path) const {
  for (const Table& t : tables_)
    if (t.path == path) return &t;
  return nullptr;
}

const SceneSchema* SchemaRegistry::scene(const std::string& name) const {
  for (const SceneSchema& s : scenes_)
    if (s.name == name) return &s;
  return nullptr;
}

std::string SchemaRegistry::markdown() const {
  std::ostringstream md;
  md << "# drillsim case files\n\n"
     << "<!-- Generated by `drillsim schema` from the schema in the code: do not edit by hand.\n"
     << "     Regenerate with: build/bin/drillsim schema > docs/CASES.md -->\n\n"
     << "A case file is TOML. Run it with `drillsim run CASE.toml`, or validate it with\n"
     << "`drillsim check CASE.toml`. Top-level keys:\n\n"
     << "| key | type | description |\n"
     << "|---|---|---|\n"
     << "| `scene` | string or array of strings | required: the scene(s) to run, in order, "
        "into one HDF5 file (each under the group `/<scene>`) |\n"
     << "| `title` | string | optional free text stored with the results |\n\n"
     << "Every other top-level key is a table read by the scene(s) (listed below); any other "
        "key is rejected.\n"
     << "Fields left out take their default. Any field can be overridden on the command line "
        "with\n"
     << "`--set table.field=value` (the value is TOML: `--set solver.method=\"bdf\"`; a bare "
        "word is taken\n"
     << "as a string); an item of an array of tables is addressed by its 0-based index, e.g.\n"
     << "`--set string.section.0.length_m=300`.\n\n"
     << "Allowed ranges: `[a, b]` includes the end, `(a, b)` excludes it. Real fields accept "
        "integers\n"
     << "(`100`) and floats (`1e5`), never nan or inf; integer fields accept integers only.\n\n";

  md << "## Scenes\n\n";
  if (scenes_.empty()) md << "_No scenes are registered in this build._\n\n";
  for (const SceneSchema& s : scenes_) {
    md << "### `" << s.name << "`\n\n";
    if (!s.doc.empty()) md << s.doc << "\n\n";
    std::vector<std::string> ts;
    for (const std::string& p : s.tables) {
      const Table* t = table(p);
      ts.push_back(t ? table_heading(*t) : "`[" + p + "]`");
    }
    md << "Tables: " << (ts.empty() ? std::string("none") : join(ts, ", ")) << "\n\n";
  }

  md << "## Tables\n\n";
  if (tables_.empty()) md << "_No tables are registered in this build._\n\n";
  for (const Table& t : tables_) {
    md << "### " << table_heading(t) << "\n\n";
    if (!t.doc.empty()) md << t.doc << "\n\n";
    if (t.array) {
      md << "Array of tables: ";
      if (t.max_items == std::numeric_limits<std::size_t>::max())
        md << "at least " << t.min_items;
      else if (t.min_items == t.max_items)
        md << "exactly " << t.min_items;
      else
        md << t.min_items << " to " << t.max_items;
      md << " items.\n\n";
    }
    std::vector<std::string> users;
    for (const SceneSchema& s : scenes_)
      if (std::find(s.tables.begin(), s.tables.end(), t.path) != s.tables.end())
        users.push_back("`" + s.name + "`");
    md << "Used by: " << (users.empty() ? std::string("no scene") : join(users, ", "))
       << "\n\n";
    if (t.fields.empty()) {
      md << "_No fields._\n\n";
      continue;
    }
    md << "| key | type | unit | default | allowed | description |\n"
       << "|---|---|---|---|---|---|\n";
    for (const Field& f : t.fields) {
      md << "| `" << f.name << "` | " << kind_name(f.kind) << " | " << md_cell(f.unit) << " | `"
         << md_cell(format_value(f.def)) << "` | " << md_cell(f.range_text()) << " | "
         << md_cell(f.doc) << " |\n";
    }
    md << "\n";
  }
  std::string out = md.str();
  while (out.size() >= 2 && out[out.size() - 1] == '\n' && out[out.size() - 2] == '\n')
    out.pop_back();
  return out;
}

SchemaRegistry& registry() {
  static SchemaRegistry reg;
  return reg;
}

}  // namespace drillsim::app
