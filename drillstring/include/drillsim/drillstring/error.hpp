#pragma once
// Parameter errors of the drill-string library: the field and the range are data
// (params::FieldError, docs/DESIGN.md §7), and the type is a std::invalid_argument as every
// other input error of the library.
#include "drillsim/params/descriptor.hpp"

#include <optional>
#include <string>

namespace drillsim::ds {

class ParameterError : public params::FieldError {
 public:
  /// Message "drillstring: field 'bit.radius_m' = -1 is out of range: allowed (0, 1] (detail)".
  ParameterError(const std::string& field, double value, const std::string& allowed, const std::string& detail = {},
                 std::string key = {}, std::optional<params::Range> range = std::nullopt)
      : params::FieldError("drillstring: field '" + field + "' = " + params::format_number(value) +
                               " is out of range: allowed " + allowed + (detail.empty() ? "" : " (" + detail + ")"),
                           field, value, allowed, detail, std::move(key), range) {}
};

/// The range checks of a descriptor table (params::check), throwing ParameterError.
template <class S>
void check_fields(const S& s, const params::Descriptor<S>& d, const std::string& prefix) {
  params::check<ParameterError>(s, d, prefix);
}

}  // namespace drillsim::ds
