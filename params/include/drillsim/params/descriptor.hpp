#pragma once
// Parameter descriptors: a parameter struct of dem/, drillstring/ or coupling/ publishes one
// table of its fields (case key, member, unit, default, allowed range, doc, enum names). The
// struct's validate() checks the ranges from it; the app builds its case tables, the --set
// checks, the messages and docs/CASES.md from the same table (docs/DESIGN.md §7), so a range
// or a default is written once. Header-only, standard library only.
//
//   const params::Descriptor<LinearContactParams>& LinearContactParams::descriptor() {
//     static const params::Descriptor<LinearContactParams> d{"contact.", {
//         params::real<&LinearContactParams::modulus_Pa>("contact_modulus_Pa", "Pa", 62e9, 0, 1e13,
//                                                       "contact modulus", true).named("modulus_Pa"), ...}};
//     return d;
//   }
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace drillsim::params {

/// What a field holds (a member of that type, or an enum given by its names).
enum class Kind { Real, Int, Bool, Enum, Text, RealList };

/// Shortest round-trip text of a number; integral values without exponent ("100000", "0.1",
/// "1e-09", "inf", "nan"). Shared by the libraries' messages and the case layer.
inline std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (v == 0.0) return "0";
  if (v == std::floor(v) && std::fabs(v) < 1e15) return std::to_string(static_cast<long long>(v));
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

/// Allowed interval of a number (Real, Int, RealList items); infinite ends are never accepted.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;  ///< true: x > lo (else x >= lo)
  bool hi_open = false;

  bool contains(double x) const {
    if (std::isnan(x) || std::isinf(x)) return false;
    if (lo_open ? !(x > lo) : !(x >= lo)) return false;
    return hi_open ? x < hi : x <= hi;
  }
  /// "(0, 1e+13]" style; integral: the full long range reads as unbounded ("[1, inf)").
  std::string text(bool integral = false) const {
    auto unbounded = [&](double x) { return std::isinf(x) || (integral && std::fabs(x) >= 9.2e18); };
    auto bound = [&](double x) { return unbounded(x) ? std::string(x > 0 ? "inf" : "-inf") : format_number(x); };
    std::string out(1, lo_open || unbounded(lo) ? '(' : '[');
    out += bound(lo) + ", " + bound(hi);
    out += hi_open || unbounded(hi) ? ')' : ']';
    return out;
  }
  Range scaled(double s) const { return {lo * s, hi * s, lo_open, hi_open}; }
};

/// A parameter outside what its field allows, with the field and the range as data (a case
/// layer names its own key and never parses the message). Libraries derive their error types
/// from it (dem::ParameterError, ds::ParameterError), so a catch of std::invalid_argument still
/// sees it.
class FieldError : public std::invalid_argument {
 public:
  FieldError(const std::string& message, std::string field, double value, std::string allowed,
             std::string detail = {}, std::string key = {}, std::optional<Range> range = std::nullopt)
      : std::invalid_argument(message),
        field_(std::move(field)),
        key_(std::move(key)),
        value_(value),
        allowed_(std::move(allowed)),
        detail_(std::move(detail)),
        range_(range) {}
  const std::string& field() const { return field_; }    ///< engine name with its prefix: "bond.modulus_Pa"
  const std::string& key() const { return key_; }        ///< case key of a described field, else ""
  double value() const { return value_; }
  const std::string& allowed() const { return allowed_; }  ///< "> 0", "[0, 1]", "one of: none, C, D"
  const std::string& detail() const { return detail_; }    ///< "" or why
  const std::optional<Range>& range() const { return range_; }  ///< the interval, when one was violated
  /// "allowed (detail)": what a case layer puts after its own field name.
  std::string allowed_text() const { return detail_.empty() ? allowed_ : allowed_ + " (" + detail_ + ")"; }

 private:
  std::string field_, key_;
  double value_;
  std::string allowed_, detail_;
  std::optional<Range> range_;
};

/// One field of parameter struct S.
template <class S>
struct Field {
  std::string key;   ///< case key, with the unit in the name where it has one ("contact_modulus_Pa")
  std::string name;  ///< engine name after the descriptor's prefix ("modulus_Pa"); "" = key
  Kind kind = Kind::Real;
  std::string unit;  ///< of the case value ("m", "-", "deg"; "" for text, booleans, enums)
  std::string doc;   ///< one line
  double def = 0.0;  ///< case default: Real, Int, Bool (0/1), Enum (the enumerator's value)
  std::string def_text;          ///< Text default
  std::vector<double> def_list;  ///< RealList default
  Range range;                   ///< of the case value (Real, Int, RealList items)
  std::vector<std::string> names;  ///< Enum: the case names, in reference order
  std::vector<int> values;         ///< Enum: the enumerator of each name
  std::size_t min_len = 0, max_len = std::numeric_limits<std::size_t>::max();  ///< RealList
  /// member value = case value × scale (a case in degrees for a member in radians).
  double scale = 1.0;
  /// false: validate() does not check the range, the case layer still does (a value the
  /// engine derives or a scene sets from its own tables: a hashed tile seed, an operating point).
  bool checked = true;
  double (*get)(const S&) = nullptr;  ///< Real, Int, Bool, Enum (the enumerator's value): the member
  void (*set)(S&, double) = nullptr;
  std::string (*get_text)(const S&) = nullptr;
  void (*set_text)(S&, const std::string&) = nullptr;
  std::vector<double> (*get_list)(const S&) = nullptr;
  void (*set_list)(S&, const std::vector<double>&) = nullptr;

  const std::string& engine_name() const { return name.empty() ? key : name; }
  bool integral() const { return kind == Kind::Int; }
  /// Chainable modifiers for a readable table.
  Field named(std::string n) && { name = std::move(n); return std::move(*this); }
  Field scaled(double s) && { scale = s; return std::move(*this); }
  Field unchecked() && { checked = false; return std::move(*this); }
  Field setter(void (*f)(S&, double)) && { set = f; return std::move(*this); }
};

/// The table of a struct: its fields in case order, the prefix its validate() puts before the
/// engine names in messages, and an optional step after filling (e.g. a distribution without
/// spread becomes constant).
template <class S>
struct Descriptor {
  std::string prefix;
  std::vector<Field<S>> fields;
  void (*finish)(S&) = nullptr;

  const Field<S>* find(const std::string& key) const {
    for (const Field<S>& f : fields)
      if (f.key == key) return &f;
    return nullptr;
  }
  /// The field an engine name (with prefix, as FieldError::field() gives it) belongs to.
  const Field<S>* by_engine_name(const std::string& field) const {
    if (field.compare(0, prefix.size(), prefix) != 0) return nullptr;
    const std::string rest = field.substr(prefix.size());
    for (const Field<S>& f : fields)
      if (f.engine_name() == rest) return &f;
    return nullptr;
  }
};

// ------------------------------------------------------------------------------------------
// Builders. The member is a pointer-to-member path: real<&Rolling::angle, &Distribution::mean>.

namespace detail {
template <class C, class T>
C class_of(T C::*);
template <auto M>
using owner_t = decltype(class_of(M));

template <auto First, auto... Rest, class X>
constexpr auto& access(X& x) {
  if constexpr (sizeof...(Rest) == 0)
    return x.*First;
  else
    return access<Rest...>(x.*First);
}
/// A field's identity: key, kind, unit, doc (the builders add the member and the values).
template <class S>
Field<S> base(std::string key, Kind kind, std::string unit, std::string doc) {
  Field<S> f;
  f.key = std::move(key);
  f.kind = kind;
  f.unit = std::move(unit);
  f.doc = std::move(doc);
  return f;
}
}  // namespace detail

template <auto First, auto... Rest>
auto real(std::string key, std::string unit, double def, double lo, double hi, std::string doc, bool lo_open = false,
          bool hi_open = false) {
  using S = detail::owner_t<First>;
  Field<S> f = detail::base<S>(std::move(key), Kind::Real, std::move(unit), std::move(doc));
  f.def = def;
  f.range = {lo, hi, lo_open, hi_open};
  f.get = +[](const S& s) { return static_cast<double>(detail::access<First, Rest...>(s)); };
  f.set = +[](S& s, double v) { detail::access<First, Rest...>(s) = v; };
  return f;
}

/// An integer member (int, long, std::uint64_t, std::size_t); values pass through double (exact
/// below 2^53).
template <auto M>
auto integer(std::string key, long def, long lo, long hi, std::string doc) {
  using S = detail::owner_t<M>;
  using T = std::remove_cvref_t<decltype(std::declval<S&>().*M)>;
  Field<S> f = detail::base<S>(std::move(key), Kind::Int, "", std::move(doc));
  f.def = static_cast<double>(def);
  f.range = {static_cast<double>(lo), static_cast<double>(hi), false, false};
  f.get = +[](const S& s) { return static_cast<double>(s.*M); };
  f.set = +[](S& s, double v) { s.*M = static_cast<T>(v); };
  return f;
}

template <auto M>
auto boolean(std::string key, bool def, std::string doc) {
  using S = detail::owner_t<M>;
  Field<S> f = detail::base<S>(std::move(key), Kind::Bool, "", std::move(doc));
  f.def = def ? 1.0 : 0.0;
  f.get = +[](const S& s) { return (s.*M) ? 1.0 : 0.0; };
  f.set = +[](S& s, double v) { s.*M = v != 0.0; };
  return f;
}

/// An enum member (or a path to one), with its case names: {{"uniform", Kind::Uniform}, ...} in
/// the order the reference lists them; def names the default.
template <auto First, auto... Rest, class E>
auto enumeration(std::string key, const std::string& def, std::vector<std::pair<std::string, E>> names,
                 std::string doc) {
  using S = detail::owner_t<First>;
  static_assert(std::is_enum_v<E>, "enumeration<> needs an enum member");
  Field<S> f = detail::base<S>(std::move(key), Kind::Enum, "", std::move(doc));
  bool found = false;
  for (const auto& [n, e] : names) {
    f.names.push_back(n);
    f.values.push_back(static_cast<int>(e));
    if (n == def) f.def = static_cast<double>(static_cast<int>(e)), found = true;
  }
  if (!found) throw std::logic_error("params: default '" + def + "' of " + f.key + " is not one of its names");
  f.get = +[](const S& s) { return static_cast<double>(static_cast<int>(detail::access<First, Rest...>(s))); };
  f.set = +[](S& s, double v) { detail::access<First, Rest...>(s) = static_cast<E>(static_cast<int>(v)); };
  return f;
}

template <auto M>
auto text(std::string key, std::string def, std::string doc) {
  using S = detail::owner_t<M>;
  Field<S> f = detail::base<S>(std::move(key), Kind::Text, "", std::move(doc));
  f.def_text = std::move(def);
  f.get_text = +[](const S& s) { return std::string(s.*M); };
  f.set_text = +[](S& s, const std::string& v) { s.*M = v; };
  return f;
}

template <auto M>
auto real_list(std::string key, std::string unit, std::vector<double> def, double lo, double hi, std::size_t min_len,
               std::size_t max_len, std::string doc) {
  using S = detail::owner_t<M>;
  Field<S> f = detail::base<S>(std::move(key), Kind::RealList, std::move(unit), std::move(doc));
  f.def_list = std::move(def);
  f.range = {lo, hi, false, false};
  f.min_len = min_len;
  f.max_len = max_len;
  f.get_list = +[](const S& s) { return std::vector<double>(s.*M); };
  f.set_list = +[](S& s, const std::vector<double>& v) { s.*M = v; };
  return f;
}

// ------------------------------------------------------------------------------------------
// Enum names.

/// "a, b, c".
inline std::string join_names(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) out += (i ? ", " : "") + names[i];
  return out;
}

/// The enumerator an Enum field's name stands for; FieldError naming the allowed names otherwise.
template <class E, class S>
E parse_enum(const Field<S>& f, const std::string& name, const std::string& prefix = {}) {
  for (std::size_t i = 0; i < f.names.size(); ++i)
    if (f.names[i] == name) return static_cast<E>(f.values[i]);
  const std::string allowed = "one of: " + join_names(f.names);
  throw FieldError("field '" + prefix + f.engine_name() + "' = \"" + name + "\" is not allowed: " + allowed,
                   prefix + f.engine_name(), std::numeric_limits<double>::quiet_NaN(), allowed, "", f.key);
}
/// The case name of enumerator value v of an Enum field ("?" when it has none).
template <class S>
const std::string& enum_name(const Field<S>& f, int v) {
  static const std::string unknown = "?";
  for (std::size_t i = 0; i < f.values.size(); ++i)
    if (f.values[i] == v) return f.names[i];
  return unknown;
}

// ------------------------------------------------------------------------------------------
// Defaults and checks.

/// S{} with every described field at its case default (the descriptor's finish applied).
template <class S>
S defaults(const Descriptor<S>& d, S s = S{}) {
  for (const Field<S>& f : d.fields) {
    if (f.set) f.set(s, f.def * (f.kind == Kind::Real ? f.scale : 1.0));
    if (f.set_text) f.set_text(s, f.def_text);
    if (f.set_list) f.set_list(s, f.def_list);
  }
  if (d.finish) d.finish(s);
  return s;
}

/// Check every checked field of s against its range (in member units: bounds × scale), enum
/// indices against the names and list lengths; throws Error(field, value, allowed, detail, key,
/// range), Error deriving from FieldError. The first violation in table order wins.
template <class Error, class S>
void check(const S& s, const Descriptor<S>& d, const std::string& prefix) {
  for (const Field<S>& f : d.fields) {
    if (!f.checked) continue;
    const std::string field = prefix + f.engine_name();
    switch (f.kind) {
      case Kind::Real:
      case Kind::Int: {
        const Range r = f.kind == Kind::Real ? f.range.scaled(f.scale) : f.range;
        const double v = f.get(s);
        if (!r.contains(v)) throw Error(field, v, r.text(f.integral()), std::string(), f.key, r);
        break;
      }
      case Kind::Enum: {
        const double v = f.get(s);
        if (enum_name(f, static_cast<int>(v)) == "?")
          throw Error(field, v, "one of: " + join_names(f.names), std::string(), f.key, std::nullopt);
        break;
      }
      case Kind::RealList: {
        const std::vector<double> v = f.get_list(s);
        if (v.size() < f.min_len || v.size() > f.max_len)
          throw Error(field, static_cast<double>(v.size()),
                      std::to_string(f.min_len) + " to " + std::to_string(f.max_len) + " items", std::string(), f.key,
                      std::nullopt);
        for (double x : v)
          if (!f.range.contains(x)) throw Error(field, x, "items in " + f.range.text(), std::string(), f.key, f.range);
        break;
      }
      case Kind::Bool:
      case Kind::Text: break;
    }
  }
}

}  // namespace drillsim::params
