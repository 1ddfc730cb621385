// Case loading: TOML (toml++) → --set overrides → validation against the scenes' schema tables
// → a Case with every default filled in. Every problem with the input is an InputError whose
// message names the source (file or --set), the field, the value and what is allowed.
#include "drillsim/app/case.hpp"

#include "drillsim/util/text.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <tuple>

namespace drillsim::app {

namespace {

const std::string kSetSource = "--set";

using util::join;

std::string join_path(const std::string& a, const std::string& b) {
  return a.empty() ? b : a + "." + b;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

/// Optimal-string-alignment distance (Levenshtein plus adjacent transpositions), ignoring case.
std::size_t edit_distance(const std::string& a0, const std::string& b0) {
  std::string a = a0, b = b0;
  for (char& c : a) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (char& c : b) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

/// " did you mean 'X'?" when a candidate is close to key, else " valid keys here: ...".
/// Candidates are local names; prefix is prepended to the suggestion.
std::string suggestion(const std::string& key, const std::vector<std::string>& candidates,
                       const std::string& prefix) {
  if (candidates.empty()) return " (no keys are allowed here)";
  std::size_t best = std::string::npos;
  std::string best_name;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(key, c);
    if (d < best) {
      best = d;
      best_name = c;
    }
  }
  const std::size_t threshold = std::max<std::size_t>(2, key.size() / 3);
  if (best <= threshold) return ": did you mean '" + join_path(prefix, best_name) + "'?";
  std::vector<std::string> quoted;
  for (const std::string& c : candidates) {
    std::string q = "'";
    q += join_path(prefix, c);
    q += "'";
    quoted.push_back(std::move(q));
  }
  return "; valid keys here: " + join(quoted, ", ");
}

std::string line_note(const toml::source_region& r) {
  if (r.begin.line == 0) return {};
  if (r.path && *r.path == kSetSource) return {};
  return " (line " + std::to_string(r.begin.line) + ")";
}

/// A node as short text for messages: long strings and arrays are cut (format_value_brief),
/// nested arrays beyond three levels shown as [...], tables as {...}.
std::string brief(const toml::node& n, int level = 0) {
  if (const toml::array* a = n.as_array()) {
    if (level >= 3) return "[...]";
    std::string out = "[";
    const std::size_t shown = std::min(a->size(), kBriefItems);
    for (std::size_t i = 0; i < shown; ++i) out += (i ? ", " : "") + brief(*a->get(i), level + 1);
    if (a->size() > shown) out += ", ... (" + std::to_string(a->size()) + " items)";
    return out + "]";
  }
  if (n.is_table()) return "{...}";
  if (n.is_string()) return format_value_brief(*n.value<std::string>());
  std::ostringstream os;
  n.visit([&](const auto& v) { os << v; });
  return os.str();
}

/// "string \"abc\"", "integer 3", "float 2.5", "boolean true", "array [1, 2]", "table".
std::string describe(const toml::node& n) {
  std::ostringstream os;
  switch (n.type()) {
    case toml::node_type::string: os << "string " << format_value_brief(*n.value<std::string>()); break;
    case toml::node_type::integer: os << "integer " << *n.value<int64_t>(); break;
    case toml::node_type::floating_point: os << "float " << format_number(*n.value<double>()); break;
    case toml::node_type::boolean: os << "boolean " << (*n.value<bool>() ? "true" : "false"); break;
    case toml::node_type::array: os << "array " << brief(n); break;
    case toml::node_type::table: os << "a table"; break;
    case toml::node_type::date: os << "date " << *n.as_date(); break;
    case toml::node_type::time: os << "time " << *n.as_time(); break;
    case toml::node_type::date_time: os << "date-time " << *n.as_date_time(); break;
    default: os << "nothing"; break;
  }
  return os.str();
}

std::string unit_note(const Field& f) {
  if (f.unit.empty() || f.unit == "-") return {};
  return " [" + f.unit + "]";
}

std::string expected_text(const Field& f) {
  switch (f.kind) {
    case Kind::Real: return "a real number" + unit_note(f);
    case Kind::Int: return "an integer";
    case Kind::Bool: return "a boolean (true or false)";
    case Kind::String:
      return f.choices.empty() ? "a string" : "a string (one of: " + join(f.choices, ", ") + ")";
    case Kind::RealList: return "an array of real numbers" + unit_note(f);
  }
  return {};
}

std::string with_doc(const std::string& msg, const std::string& doc) {
  return doc.empty() ? msg : msg + " — " + doc;
}

/// Items of toml::node with the right C++ type, or nullopt.
std::optional<double> as_real(const toml::node& n) {
  if (n.is_integer()) return static_cast<double>(*n.value<int64_t>());
  if (n.is_floating_point()) return *n.value<double>();
  return std::nullopt;
}

/// Paths of the tables the selected scenes read, plus their proper prefixes.
struct Layout {
  std::vector<std::string> used;      ///< in scene order, without duplicates
  std::set<std::string> used_set;
  std::set<std::string> prefixes;     ///< "string" for "string.section" (when not itself used)

  bool is_used(const std::string& p) const { return used_set.count(p) > 0; }
  bool is_prefix(const std::string& p) const { return prefixes.count(p) > 0; }
  /// Direct child table names (local) of path p ("" = root).
  std::vector<std::string> children(const std::string& p) const {
    std::vector<std::string> out;
    auto add = [&](const std::string& full) {
      const std::string head = p.empty() ? "" : p + ".";
      if (full.size() <= head.size() || full.compare(0, head.size(), head) != 0) return;
      std::string rest = full.substr(head.size());
      rest = rest.substr(0, rest.find('.'));
      if (std::find(out.begin(), out.end(), rest) == out.end()) out.push_back(rest);
    };
    for (const std::string& u : used) add(u);
    return out;
  }
};

/// Deepest nesting a case file may have (tables from headers and dotted keys, arrays, inline
/// tables). Case tables are a few levels deep; the limit is there because toml++ and the code
/// walking the parsed tree recurse once per level, so tens of thousands of levels would
/// overflow the stack instead of being reported.
constexpr int kMaxTomlDepth = 100;

/// Throws InputError when text nests deeper than kMaxTomlDepth. A lexer just good enough to
/// count levels (strings and comments skipped, dots counted in keys only); syntax errors are
/// left to the parser.
void check_toml_depth(const std::string& text, const std::string& source) {
  const std::size_t n = text.size();
  std::size_t i = 0;
  int line = 1;
  int header_depth = 0;  // levels opened by the current [table] header
  int key_depth = 0;     // header_depth + segments of the top-level key being read
  struct Open {
    char c;
    int key_segments;  // '{' only: segments of the key being read inside it
  };
  std::vector<Open> stack;
  auto fail = [&](int depth) {
    std::size_t b = text.rfind('\n', i == 0 ? 0 : i - 1);
    b = b == std::string::npos ? 0 : b + 1;
    std::string snippet = text.substr(b, std::min<std::size_t>(40, n - b));
    snippet = snippet.substr(0, snippet.find('\n'));
    throw InputError(source + ":" + std::to_string(line) + ": TOML nesting too deep: at least " +
                     std::to_string(depth) + " levels (tables, dotted keys, arrays and inline "
                     "tables) at '" + snippet + "...'; allowed at most " +
                     std::to_string(kMaxTomlDepth) + " levels");
  };
  auto depth_now = [&] {
    int d = key_depth;
    for (const Open& o : stack) d += 1 + o.key_segments;
    return d;
  };
  auto check = [&] {
    const int d = depth_now();
    if (d > kMaxTomlDepth) fail(d);
  };
  auto starts = [&](const char* s) { return text.compare(i, std::strlen(s), s) == 0; };
  // Skip a string starting at i (basic, literal, or their multi-line forms).
  auto skip_string = [&] {
    const char q = text[i];
    const std::string triple(3, q);
    const bool multi = starts(triple.c_str());
    i += multi ? 3 : 1;
    while (i < n) {
      const char c = text[i];
      if (c == '\n') {
        ++line;
        if (!multi) return;  // unterminated: the parser reports it
      }
      if (q == '"' && c == '\\') {
        if (i + 1 < n && text[i + 1] == '\n') ++line;
        i += 2;
        continue;
      }
      if (multi ? starts(triple.c_str()) : c == q) {
        i += multi ? 3 : 1;
        while (multi && i < n && text[i] == q) ++i;  // """a"""" ends with a quote inside
        return;
      }
      ++i;
    }
  };
  auto skip_comment = [&] {
    while (i < n && text[i] != '\n') ++i;
  };
  // Read a (dotted) key up to '=' or stop; returns its segment count.
  auto read_key = [&](const char* stop) {
    int segments = 1;
    while (i < n && text[i] != '=' && !std::strchr(stop, text[i])) {
      if (text[i] == '\n') return segments;  // malformed: the parser reports it
      if (text[i] == '"' || text[i] == '\'') {
        skip_string();
        continue;
      }
      if (text[i] == '.') ++segments;
      ++i;
    }
    return segments;
  };

  bool line_start = true;
  while (i < n) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      ++i;
      if (stack.empty()) line_start = true;
      continue;
    }
    if (c == ' ' || c == '\t' || c == '\r') {
      ++i;
      continue;
    }
    if (c == '#') {
      skip_comment();
      continue;
    }
    if (line_start) {
      line_start = false;
      if (c == '[') {  // [table] or [[array.of.tables]]
        const bool aot = starts("[[");
        i += aot ? 2 : 1;
        header_depth = read_key("]") + (aot ? 1 : 0);
        key_depth = header_depth;
        check();
        while (i < n && text[i] != '\n') ++i;
        continue;
      }
      key_depth = header_depth + read_key("");
      check();
      if (i < n && text[i] == '=') ++i;
      continue;
    }
    // Inside a value.
    if (c == '"' || c == '\'') {
      skip_string();
    } else if (c == '[') {
      stack.push_back({'[', 0});
      check();
      ++i;
    } else if (c == '{' || (c == ',' && !stack.empty() && stack.back().c == '{')) {
      if (c == '{') stack.push_back({'{', 0});
      ++i;
      while (i < n && (text[i] == ' ' || text[i] == '\t')) ++i;
      if (i < n && text[i] != '}') {
        stack.back().key_segments = read_key("}");
        check();
        if (i < n && text[i] == '=') ++i;
      }
      check();
    } else if (c == ']' || c == '}') {
      if (!stack.empty()) stack.pop_back();
      ++i;
    } else {
      ++i;
    }
  }
}

class Loader {
 public:
  Loader(const SchemaRegistry& reg, std::string file) : reg_(reg), file_(std::move(file)) {}

  Case load(const std::string& text, const std::vector<std::string>& overrides) {
    check_toml_depth(text, file_);
    toml::table root;
    try {
      root = toml::parse(text, file_);
    } catch (const toml::parse_error& e) {
      const auto& b = e.source().begin;
      throw InputError(file_ + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) +
                       ": TOML syntax error: " + std::string(e.description()));
    }
    Case c;
    c.file_ = file_;
    c.text_ = text;
    for (const std::string& o : overrides) {
      apply_override(root, o);
      c.overrides_ += o + "\n";
    }
    read_scenes(root, c);
    build_layout(c);
    for (const std::string& p : layout_.used) {
      const Table* t = reg_.table(p);
      if (!t->array) c.tables_[p] = defaults(*t, p);
    }
    walk(root, "", "", nullptr, c);
    for (const std::string& p : layout_.used) {
      const Table* t = reg_.table(p);
      if (!t->array) continue;
      auto& items = c.arrays_[p];  // creates the empty array when absent from the file
      try {
        check_count(*t, items.size(), p, file_);
      } catch (const InputError& e) {
        errors_.push_back({0, std::numeric_limits<long>::max(), 0, e.what()});
      }
    }
    if (!errors_.empty()) {
      std::stable_sort(errors_.begin(), errors_.end(), [](const Located& a, const Located& b) {
        return std::tie(a.from_set, a.line, a.column) < std::tie(b.from_set, b.line, b.column);
      });
      std::vector<std::string> msgs;
      for (const Located& e : errors_) msgs.push_back(e.msg);
      throw InputError(msgs);
    }
    return c;
  }

 private:
  const SchemaRegistry& reg_;
  std::string file_;
  Layout layout_;
  std::set<std::string> set_paths_;  ///< display paths written or created by --set
  struct Located {
    int from_set;  ///< --set errors after the file's
    long line, column;
    std::string msg;
  };
  std::vector<Located> errors_;  ///< of the validation walk, reported together

  const std::string& source(const std::string& display) const {
    return set_paths_.count(display) ? kSetSource : file_;
  }

  CaseTable defaults(const Table& t, const std::string& display) const {
    std::map<std::string, Value> values;
    for (const Field& f : t.fields) values[f.name] = f.def;
    return CaseTable(display, file_, std::move(values));
  }

  void check_count(const Table& t, std::size_t n, const std::string& display,
                   const std::string& src) const {
    if (n >= t.min_items && n <= t.max_items) return;
    std::string allowed;
    if (t.max_items == std::numeric_limits<std::size_t>::max())
      allowed = "at least " + std::to_string(t.min_items);
    else if (t.min_items == t.max_items)
      allowed = "exactly " + std::to_string(t.min_items);
    else
      allowed = std::to_string(t.min_items) + " to " + std::to_string(t.max_items);
    throw InputError(with_doc(src + ": '" + display + "' has " + std::to_string(n) +
                                  " items ([[" + t.path + "]]): allowed " + allowed + " items",
                              t.doc));
  }

  // ------------------------------------------------------------------------------------------
  // --set

  /// Candidate keys (local names) inside registered table path p ("" = root), registry-wide.
  std::vector<std::string> registry_children(const std::string& p) const {
    std::vector<std::string> out;
    if (p.empty()) {
      out = {"scene", "title"};
    } else if (const Table* t = reg_.table(p)) {
      for (const Field& f : t->fields) out.push_back(f.name);
    }
    const std::string head = p.empty() ? "" : p + ".";
    for (const Table& t : reg_.tables()) {
      if (t.path.size() <= head.size() || t.path.compare(0, head.size(), head) != 0) continue;
      std::string rest = t.path.substr(head.size());
      rest = rest.substr(0, rest.find('.'));
      if (std::find(out.begin(), out.end(), rest) == out.end()) out.push_back(rest);
    }
    return out;
  }

  bool registry_has_prefix(const std::string& p) const {
    for (const Table& t : reg_.tables())
      if (t.path.size() > p.size() && t.path.compare(0, p.size() + 1, p + ".") == 0) return true;
    return false;
  }

  void apply_override(toml::table& root, const std::string& text) {
    const std::string what = "--set '" + text + "'";
    const auto eq = text.find('=');
    if (eq == std::string::npos)
      throw InputError(what + ": expected key=value, e.g. --set bit.radius_m=0.1");
    const std::string key = trim(text.substr(0, eq));
    const std::string val = trim(text.substr(eq + 1));
    std::vector<std::string> segs;
    for (std::size_t start = 0;;) {
      const auto dot = key.find('.', start);
      segs.push_back(trim(key.substr(start, dot == std::string::npos ? dot : dot - start)));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    for (const std::string& s : segs)
      if (s.empty()) throw InputError(what + ": malformed key '" + key + "'");

    // Parse the value as TOML; anything that is not a single TOML value is a string.
    toml::table parsed;
    bool is_toml = false;
    check_toml_depth("v = " + val, kSetSource + " '" + key + "'");
    try {
      parsed = toml::parse("v = " + val, kSetSource);
      is_toml = parsed.size() == 1 && parsed.contains("v");
    } catch (const toml::parse_error&) {
      is_toml = false;
    }
    if (!is_toml) {
      parsed = toml::table{};
      parsed.insert("v", val);
    }
    const toml::node& value = *parsed.get("v");

    toml::table* cur = &root;
    std::string tpath, display;
    for (std::size_t i = 0; i + 1 < segs.size(); ++i) {
      const std::string cand = join_path(tpath, segs[i]);
      const Table* t = reg_.table(cand);
      if (!t && !registry_has_prefix(cand)) {
        throw InputError(kSetSource + ": unknown key '" + join_path(display, segs[i]) + "'" +
                         suggestion(segs[i], registry_children(tpath), display));
      }
      const std::string here = join_path(display, segs[i]);
      toml::node* n = cur->get(segs[i]);
      if (t && t->array) {
        if (i + 2 >= segs.size())
          throw InputError(what + ": '" + cand + "' is an array of tables: name an item by its " +
                           "0-based index, e.g. " + cand + ".0." +
                           (t->fields.empty() ? "FIELD" : t->fields.front().name));
        const std::string& idx_text = segs[i + 1];
        const bool digits = std::all_of(idx_text.begin(), idx_text.end(),
                                        [](char ch) { return ch >= '0' && ch <= '9'; });
        if (!digits || idx_text.size() > 9)
          throw InputError(what + ": '" + idx_text + "' is not an item index of '" + cand +
                           "' (an array of tables; items are numbered from 0)");
        const std::size_t idx = std::stoul(idx_text);
        toml::array* arr = n ? n->as_array() : nullptr;
        const std::size_t count = arr ? arr->size() : 0;
        if (n && !arr)
          throw InputError(what + ": '" + here + "' in " + file_ + " is not an array of tables");
        if (idx >= count)
          throw InputError(what + ": item " + std::to_string(idx) + " of '" + here +
                           "' does not exist: " + file_ + " has " + std::to_string(count) +
                           " [[" + cand + "]] item" + (count == 1 ? "" : "s") +
                           (count ? " (indices 0 to " + std::to_string(count - 1) + ")" : ""));
        toml::table* item = arr->get(idx)->as_table();
        if (!item)
          throw InputError(what + ": item " + std::to_string(idx) + " of '" + here + "' in " +
                           file_ + " is not a table");
        cur = item;
        display = here + "[" + std::to_string(idx) + "]";
        ++i;
      } else {
        if (!n) {
          cur->insert(segs[i], toml::table{});
          n = cur->get(segs[i]);
          set_paths_.insert(here);
        }
        if (!n->is_table())
          throw InputError(what + ": '" + here + "' in " + file_ + " is not a table");
        cur = n->as_table();
        display = here;
      }
      tpath = cand;
    }

    const std::string& field = segs.back();
    const std::string full = join_path(display, field);
    const Table* t = tpath.empty() ? nullptr : reg_.table(tpath);
    bool known = tpath.empty() ? (field == "scene" || field == "title") : false;
    if (t)
      for (const Field& f : t->fields) known = known || f.name == field;
    if (!known) {
      const std::string sub = join_path(tpath, field);
      if (const Table* st = reg_.table(sub)) {
        throw InputError(what + ": '" + full + "' is " +
                         (st->array ? "an array of tables; set a field of one item, e.g. " +
                                          full + ".0."
                                    : "a table; set one of its fields, e.g. " + full + ".") +
                         (st->fields.empty() ? "FIELD" : st->fields.front().name));
      }
      throw InputError(kSetSource + ": unknown key '" + full + "'" +
                       suggestion(field, registry_children(tpath), display));
    }
    value.visit([&](auto&& v) { cur->insert_or_assign(field, v); });
    set_paths_.insert(full);
  }

  // ------------------------------------------------------------------------------------------
  // scene / title

  std::string scene_list() const {
    std::vector<std::string> names;
    for (const SceneSchema& s : reg_.scenes()) names.push_back(s.name);
    return names.empty() ? "no scenes are registered in this build" : join(names, ", ");
  }

  void read_scenes(const toml::table& root, Case& c) {
    const toml::node* n = root.get("scene");
    const std::string& src = source("scene");
    if (!n)
      throw InputError(file_ + ": missing key 'scene': name the scene to run (available: " +
                       scene_list() + ")");
    std::vector<std::string> names;
    const std::string expected =
        src + ": field 'scene'" + line_note(n->source()) +
        ": expected a scene name or an array of scene names, got ";
    if (n->is_string()) {
      names.push_back(*n->value<std::string>());
    } else if (const toml::array* a = n->as_array()) {
      for (const toml::node& item : *a) {
        if (!item.is_string()) throw InputError(expected + "an array containing " + describe(item));
        names.push_back(*item.value<std::string>());
      }
      if (names.empty()) throw InputError(expected + "an empty array");
    } else {
      throw InputError(expected + describe(*n));
    }
    std::set<std::string> seen;
    for (const std::string& s : names) {
      if (!reg_.scene(s)) {
        std::vector<std::string> cands;
        for (const SceneSchema& sc : reg_.scenes()) cands.push_back(sc.name);
        std::string hint;
        if (!cands.empty()) {
          hint = suggestion(s, cands, "");
          if (hint.rfind(": did you mean", 0) != 0) hint.clear();
        }
        throw InputError(src + ": unknown scene '" + s + "'" + line_note(n->source()) + hint +
                         " (available: " + scene_list() + ")");
      }
      if (!seen.insert(s).second)
        throw InputError(src + ": scene '" + s + "' is listed twice" + line_note(n->source()));
    }
    c.scenes_ = names;
    if (const toml::node* t = root.get("title")) {
      if (!t->is_string())
        throw InputError(source("title") + ": field 'title'" + line_note(t->source()) +
                         ": expected a string, got " + describe(*t));
      c.title_ = *t->value<std::string>();
    }
  }

  void build_layout(const Case& c) {
    for (const std::string& s : c.scenes_) {
      for (const std::string& p : reg_.scene(s)->tables) {
        if (!reg_.table(p))
          throw std::logic_error("drillsim schema: scene '" + s + "' uses table '" + p +
                                 "', which is not registered");
        if (layout_.used_set.insert(p).second) layout_.used.push_back(p);
      }
    }
    for (const std::string& p : layout_.used) {
      for (auto dot = p.find('.'); dot != std::string::npos; dot = p.find('.', dot + 1)) {
        const std::string pre = p.substr(0, dot);
        const Table* t = reg_.table(pre);
        if (t && t->array)
          throw std::logic_error("drillsim schema: table '" + p +
                                 "' lies inside the array of tables '" + pre +
                                 "' (not supported)");
        if (!layout_.is_used(pre)) layout_.prefixes.insert(pre);
      }
      if (const Table* t = reg_.table(p)) {
        for (const Field& f : t->fields)
          if (layout_.is_used(join_path(p, f.name)) || layout_.is_prefix(join_path(p, f.name)))
            throw std::logic_error("drillsim schema: field '" + p + "." + f.name +
                                   "' has the name of a table");
      }
    }
  }

  // ------------------------------------------------------------------------------------------
  // Validation walk

  /// Walk TOML table t at schema path tpath (display path: "string.section[2]"); fill `into`
  /// (the CaseTable of tpath, or nullptr for the root and prefix-only tables).
  void walk(const toml::table& t, const std::string& tpath, const std::string& display,
            CaseTable* into, Case& c) {
    for (auto&& [k, node] : t) {
      try {
        walk_key(k, node, tpath, display, into, c);
      } catch (const InputError& e) {
        // Go on with the other keys; the errors are reported together, in file order.
        const auto& b = k.source().begin;
        const bool set = set_paths_.count(join_path(display, std::string(k.str()))) > 0;
        for (const std::string& m : e.all())
          errors_.push_back({set ? 1 : 0, static_cast<long>(b.line), static_cast<long>(b.column), m});
      }
    }
  }

  void walk_key(const toml::key& k, const toml::node& node, const std::string& tpath,
                const std::string& display, CaseTable* into, Case& c) {
    const Table* schema = into ? reg_.table(tpath) : nullptr;
    {
      const std::string key(k.str());
      if (tpath.empty() && (key == "scene" || key == "title")) return;
      const std::string shown = join_path(display, key);
      const std::string child = join_path(tpath, key);
      if (schema) {
        auto f = std::find_if(schema->fields.begin(), schema->fields.end(),
                              [&](const Field& fl) { return fl.name == key; });
        if (f != schema->fields.end()) {
          into->values_[key] = convert(*f, node, shown);
          into->given_.push_back(key);
          if (set_paths_.count(shown)) into->overridden_.push_back(key);
          return;
        }
      }
      const std::string& src = source(shown);
      const std::string line = line_note(k.source());
      if (layout_.is_used(child)) {
        const Table* ct = reg_.table(child);
        if (ct->array) {
          const toml::array* arr = node.as_array();
          const bool ok = arr && std::all_of(arr->begin(), arr->end(),
                                             [](const toml::node& n) { return n.is_table(); });
          if (!ok)
            throw InputError(src + ": '" + shown + "'" + line +
                             " must be an array of tables (written [[" + child +
                             "]]), got " + describe(node));
          check_count(*ct, arr->size(), shown, src);
          auto& items = c.arrays_[child];
          for (std::size_t i = 0; i < arr->size(); ++i) {
            const std::string item_display = shown + "[" + std::to_string(i) + "]";
            items.push_back(defaults(*ct, item_display));
            walk(*arr->get(i)->as_table(), child, item_display, &items.back(), c);
          }
        } else {
          if (!node.is_table())
            throw InputError(src + ": '" + shown + "'" + line + " must be a table (written [" +
                             child + "]), got " + describe(node));
          walk(*node.as_table(), child, shown, &c.tables_[child], c);
        }
        return;
      }
      if (layout_.is_prefix(child)) {
        if (!node.is_table())
          throw InputError(src + ": '" + shown + "'" + line + " must be a table, got " +
                           describe(node));
        walk(*node.as_table(), child, shown, nullptr, c);
        return;
      }
      unknown_key(key, tpath, display, schema, src, line, c);
    }
  }

  [[noreturn]] void unknown_key(const std::string& key, const std::string& tpath,
                                const std::string& display, const Table* schema,
                                const std::string& src, const std::string& line,
                                const Case& c) const {
    const std::string shown = join_path(display, key);
    const std::string child = join_path(tpath, key);
    if (reg_.table(child) || registry_has_prefix(child)) {
      throw InputError(src + ": unknown key '" + shown + "'" + line + ": table [" + child +
                       "] is not read by scene" + (c.scenes_.size() == 1 ? " " : "s ") +
                       join(c.scenes_, ", ") + " (tables read: " +
                       (layout_.used.empty() ? std::string("none") : join(layout_.used, ", ")) +
                       ")");
    }
    std::vector<std::string> cands;
    if (tpath.empty()) cands = {"scene", "title"};
    if (schema)
      for (const Field& f : schema->fields) cands.push_back(f.name);
    for (const std::string& ch : layout_.children(tpath)) cands.push_back(ch);
    throw InputError(src + ": unknown key '" + shown + "'" + line +
                     suggestion(key, cands, display));
  }

  Value convert(const Field& f, const toml::node& n, const std::string& shown) const {
    const std::string& src = source(shown);
    auto wrong_type = [&]() -> InputError {
      return InputError(with_doc(src + ": field '" + shown + "'" + line_note(n.source()) +
                                     ": expected " + expected_text(f) + ", got " + describe(n),
                                 f.doc));
    };
    const std::string allowed = f.range_text() + unit_note(f);
    auto check_real = [&](double x, const std::string& name) {
      if (!std::isfinite(x))
        throw InputError(input_message(src, name, format_number(x),
                                       "a finite number in " + allowed, f.doc));
      if (!in_range(f, x))
        throw InputError(input_message(src, name, format_number(x), allowed, f.doc));
    };
    switch (f.kind) {
      case Kind::Real: {
        const auto x = as_real(n);
        if (!x) throw wrong_type();
        check_real(*x, shown);
        return *x;
      }
      case Kind::Int: {
        if (!n.is_integer()) throw wrong_type();
        const auto x = static_cast<long>(*n.value<int64_t>());
        if (!in_range(f, static_cast<double>(x)))
          throw InputError(input_message(src, shown, std::to_string(x), allowed, f.doc));
        return x;
      }
      case Kind::Bool:
        if (!n.is_boolean()) throw wrong_type();
        return *n.value<bool>();
      case Kind::String: {
        if (!n.is_string()) throw wrong_type();
        std::string s = *n.value<std::string>();
        if (!f.choices.empty() && std::find(f.choices.begin(), f.choices.end(), s) == f.choices.end())
          throw InputError(with_doc(src + ": field '" + shown + "' = " + format_value_brief(s) +
                                        " is not a valid choice: allowed " + f.range_text(),
                                    f.doc));
        return s;
      }
      case Kind::RealList: {
        const toml::array* a = n.as_array();
        if (!a) throw wrong_type();
        std::vector<double> out;
        for (std::size_t i = 0; i < a->size(); ++i) {
          const auto x = as_real(*a->get(i));
          if (!x)
            throw InputError(with_doc(src + ": field '" + shown + "'" + line_note(n.source()) +
                                          ": expected " + expected_text(f) + ", got item " +
                                          std::to_string(i) + " = " + describe(*a->get(i)),
                                      f.doc));
          check_real(*x, shown + "[" + std::to_string(i) + "]");
          out.push_back(*x);
        }
        if (out.size() < f.min_len || out.size() > f.max_len)
          throw InputError(input_message(
              src, shown,
              out.size() > kBriefItems ? format_value_brief(out)
                                       : format_value(out) + " (" + std::to_string(out.size()) + " items)",
              allowed, f.doc));
        return out;
      }
    }
    throw std::logic_error("unreachable");
  }
};

template <class T>
const T& get_value(const CaseTable& t, const std::string& name, Kind kind) {
  auto it = t.values_.find(name);
  if (it == t.values_.end())
    throw std::logic_error("case table '" + t.path() + "' has no field '" + name + "'");
  const T* v = std::get_if<T>(&it->second);
  if (!v)
    throw std::logic_error("case field '" + t.path() + "." + name + "' is not a " +
                           kind_name(kind));
  return *v;
}

}  // namespace

std::string input_message(const std::string& file, const std::string& field,
                          const std::string& value, const std::string& allowed,
                          const std::string& detail) {
  std::string m = file + ": field '" + field + "'";
  if (!value.empty()) m += " = " + value;
  m += " is out of range";
  if (!allowed.empty()) m += ": allowed " + allowed;
  if (!detail.empty()) m += " — " + detail;
  return m;
}

double CaseTable::real(const std::string& name) const {
  return get_value<double>(*this, name, Kind::Real);
}
long CaseTable::integer(const std::string& name) const {
  return get_value<long>(*this, name, Kind::Int);
}
bool CaseTable::boolean(const std::string& name) const {
  return get_value<bool>(*this, name, Kind::Bool);
}
const std::string& CaseTable::str(const std::string& name) const {
  return get_value<std::string>(*this, name, Kind::String);
}
const std::vector<double>& CaseTable::list(const std::string& name) const {
  return get_value<std::vector<double>>(*this, name, Kind::RealList);
}
bool CaseTable::given(const std::string& name) const {
  if (!values_.count(name))
    throw std::logic_error("case table '" + path_ + "' has no field '" + name + "'");
  return std::find(given_.begin(), given_.end(), name) != given_.end();
}

void CaseTable::fail(const std::string& name, const std::string& allowed,
                     const std::string& detail) const {
  auto it = values_.find(name);
  if (it == values_.end())
    throw std::logic_error("case table '" + path_ + "' has no field '" + name + "'");
  const bool from_set =
      std::find(overridden_.begin(), overridden_.end(), name) != overridden_.end();
  const auto src = source_.find(name);
  throw InputError(input_message(from_set ? kSetSource : src != source_.end() ? src->second : file_, path_ + "." + name,
                                 format_value_brief(it->second), allowed, detail));
}

const CaseTable& Case::table(const std::string& path) const {
  auto it = tables_.find(path);
  if (it == tables_.end())
    throw std::logic_error("case has no table '" + path + "' (not read by scene(s) " +
                           join(scenes_, ", ") + ", or an array of tables)");
  return it->second;
}

const std::vector<CaseTable>& Case::array(const std::string& path) const {
  auto it = arrays_.find(path);
  if (it == arrays_.end())
    throw std::logic_error("case has no array of tables '" + path + "' (not read by scene(s) " +
                           join(scenes_, ", ") + ", or not an array)");
  return it->second;
}

std::string Case::output_path(const std::string& p) const {
  const std::filesystem::path q(p);
  if (q.is_absolute() || out_dir_.empty()) return p;
  return (std::filesystem::path(out_dir_) / q).string();
}

namespace {
std::string canonical_path(const std::string& p) {
  std::error_code ec;
  const std::filesystem::path w = std::filesystem::weakly_canonical(std::filesystem::absolute(p, ec), ec);
  return ec ? std::filesystem::absolute(p).lexically_normal().string() : w.string();
}
}  // namespace

void Case::add_input(const std::string& path) const {
  if (path.empty()) return;
  const std::string c = canonical_path(path);
  if (std::find(inputs_.begin(), inputs_.end(), c) == inputs_.end()) inputs_.push_back(c);
}

void Case::check_not_input(const std::string& path, const std::string& who) const {
  const std::string c = canonical_path(path);
  std::vector<std::string> all = inputs_;
  if (!file_.empty()) all.push_back(canonical_path(file_));
  for (const std::string& in : all)
    if (in == c)
      throw InputError(file_ + ": " + who + " = \"" + path + "\" is an input of this run (" + in +
                       "): a run never overwrites its inputs; write it elsewhere");
}

InputError::InputError(const std::vector<std::string>& msgs)
    : std::runtime_error(join(msgs, "\n")), all_(msgs) {}

namespace {
void append_table_toml(std::string& out, const Table& t, const CaseTable& ct) {
  for (const Field& f : t.fields) {
    auto v = ct.values_.find(f.name);
    if (v == ct.values_.end()) continue;
    out += f.name + " = " + format_value(v->second);
    const bool set = std::find(ct.overridden_.begin(), ct.overridden_.end(), f.name) != ct.overridden_.end();
    if (set)
      out += "  # --set";
    else if (!ct.given(f.name))
      out += "  # default";
    out += "\n";
  }
}
}  // namespace

std::string resolved_case_toml(const Case& c, const SchemaRegistry& reg) {
  std::string out = "# " + c.file() + " as the scenes read it: every field, \"# default\" where the case\n"
                    "# does not set it, \"# --set\" where the command line did.\n";
  std::vector<std::string> quoted;
  for (const std::string& s : c.scenes()) quoted.push_back(format_value(s));
  out += "scene = [" + join(quoted, ", ") + "]\n";
  if (!c.title().empty()) out += "title = " + format_value(c.title()) + "\n";
  for (const Table& t : reg.tables()) {
    if (t.array) {
      auto a = c.arrays_.find(t.path);
      if (a == c.arrays_.end()) continue;
      for (const CaseTable& item : a->second) {
        out += "\n[[" + t.path + "]]\n";
        append_table_toml(out, t, item);
      }
    } else {
      auto it = c.tables_.find(t.path);
      if (it == c.tables_.end()) continue;
      out += "\n[" + t.path + "]\n";
      append_table_toml(out, t, it->second);
    }
  }
  return out;
}

Case load_case_text(const std::string& text, const std::string& name,
                    const std::vector<std::string>& overrides, const SchemaRegistry& reg) {
  return Loader(reg, name).load(text, overrides);
}

Case load_case(const std::string& path, const std::vector<std::string>& overrides,
               const SchemaRegistry& reg) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path + ": cannot read case file: it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read case file: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path + ": cannot read case file: read error");
  return load_case_text(ss.str(), path, overrides, reg);
}

}  // namespace drillsim::app
