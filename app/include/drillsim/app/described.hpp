#pragma once
// Case tables from the libraries' parameter descriptors (params/descriptor.hpp, docs/DESIGN.md
// §7): a table's fields are taken from the descriptor of the struct they fill (key, unit,
// default, range, doc, enum names), a case table fills the struct through the same
// descriptor, and an engine error on a described field names the case key. A scene lists only
// the fields the libraries do not describe (files, presets, output switches).
#include "drillsim/app/case.hpp"
#include "drillsim/params/descriptor.hpp"

#include <initializer_list>
#include <stdexcept>
#include <string>
#include <vector>

namespace drillsim::app {

/// The schema field of a described field.
template <class S>
Field field_of(const params::Field<S>& f) {
  switch (f.kind) {
    case params::Kind::Real:
      return real(f.key, f.unit, f.def, f.range.lo, f.range.hi, f.doc, f.range.lo_open, f.range.hi_open);
    case params::Kind::Int:
      return integer(f.key, static_cast<long>(f.def), static_cast<long>(f.range.lo), static_cast<long>(f.range.hi), f.doc);
    case params::Kind::Bool: return boolean(f.key, f.def != 0.0, f.doc);
    case params::Kind::Enum: return choice(f.key, params::enum_name(f, static_cast<int>(f.def)), f.names, f.doc);
    case params::Kind::Text: return text(f.key, f.def_text, f.doc);
    case params::Kind::RealList:
      return real_list(f.key, f.unit, f.def_list, f.range.lo, f.range.hi, f.min_len, f.max_len, f.doc);
  }
  throw std::logic_error("field_of: unknown kind of " + f.key);
}

/// Every field of a descriptor, in its order.
template <class S>
std::vector<Field> fields_of(const params::Descriptor<S>& d) {
  std::vector<Field> out;
  for (const params::Field<S>& f : d.fields) out.push_back(field_of(f));
  return out;
}

/// The named fields of a descriptor, in the order given (a struct whose fields the case splits
/// over two tables, or interleaves with fields of another struct); std::logic_error on a key
/// the descriptor does not have.
template <class S>
std::vector<Field> fields_of(const params::Descriptor<S>& d, const std::vector<std::string>& keys) {
  std::vector<Field> out;
  for (const std::string& k : keys) {
    const params::Field<S>* f = d.find(k);
    if (!f) throw std::logic_error("fields_of: no described field '" + k + "'");
    out.push_back(field_of(*f));
  }
  return out;
}

/// The parts of a table's field list joined in order.
inline std::vector<Field> join_fields(std::initializer_list<std::vector<Field>> parts) {
  std::vector<Field> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

/// Set every described field the case table holds (with its default when not given; the
/// member is value × scale), then the descriptor's finish step.
template <class S>
void fill(const CaseTable& t, const params::Descriptor<S>& d, S& s) {
  for (const params::Field<S>& f : d.fields) {
    if (!t.values_.count(f.key)) continue;
    switch (f.kind) {
      case params::Kind::Real: f.set(s, f.scale == 1.0 ? t.real(f.key) : t.real(f.key) * f.scale); break;
      case params::Kind::Int: f.set(s, static_cast<double>(t.integer(f.key))); break;
      case params::Kind::Bool: f.set(s, t.boolean(f.key) ? 1.0 : 0.0); break;
      case params::Kind::Enum: {
        const std::string& name = t.str(f.key);
        for (std::size_t i = 0; i < f.names.size(); ++i)
          if (f.names[i] == name) f.set(s, static_cast<double>(f.values[i]));
        break;
      }
      case params::Kind::Text: f.set_text(s, t.str(f.key)); break;
      case params::Kind::RealList: f.set_list(s, t.list(f.key)); break;
    }
  }
  if (d.finish) d.finish(s);
}

/// The case key of an engine error when it concerns a field of d (by its engine name with the
/// descriptor's prefix, or by the key it carries); nullptr otherwise.
template <class S>
const params::Field<S>* described_field(const params::Descriptor<S>& d, const params::FieldError& e) {
  if (const params::Field<S>* f = d.by_engine_name(e.field())) return f;
  if (!e.key().empty() && e.field().compare(0, d.prefix.size(), d.prefix) == 0) return d.find(e.key());
  return nullptr;
}

}  // namespace drillsim::app
