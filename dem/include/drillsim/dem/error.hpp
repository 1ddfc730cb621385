#pragma once
// Parameter validation for the DEM library. Every check names the field, the value and the
// allowed range, so a case-file layer can pass the message straight to the user.
#include "drillsim/params/descriptor.hpp"

#include <optional>
#include <stdexcept>
#include <string>

namespace drillsim::dem {

/// Out-of-thickness depth of the 2D model: every disk is a cylinder of this length [m].
inline constexpr double kDepth_m = 1.0;

/// Thrown for invalid parameters (negative radius, zero stiffness, strengths of the wrong sign,
/// Δt above the critical step, impossible porosity target, ...).
/// The field and the range are data (params::FieldError): a case layer maps field() (or key(),
/// for a field of a descriptor table) to its own key without parsing the message.
class ParameterError : public params::FieldError {
 public:
  ParameterError(std::string field, double value, const std::string& allowed,
                 const std::string& detail = {}, std::string key = {},
                 std::optional<params::Range> range = std::nullopt);
};

/// The range checks of a descriptor table (params::check), throwing ParameterError.
template <class S>
void check_fields(const S& s, const params::Descriptor<S>& d, const std::string& prefix) {
  params::check<ParameterError>(s, d, prefix);
}

/// Message "dem: field 'bond.modulus_Pa' = -1 is out of range: allowed > 0 (detail)".
std::string parameter_message(const std::string& field, double value, const std::string& allowed,
                              const std::string& detail = {});

// Range checks used by every parameter struct's validate(); all throw ParameterError.
void require_positive(const std::string& field, double value);      ///< value > 0, finite
void require_non_negative(const std::string& field, double value);  ///< value ≥ 0, finite
void require_range(const std::string& field, double value, double lo, double hi);  ///< lo ≤ v ≤ hi
void require_finite(const std::string& field, double value);

}  // namespace drillsim::dem
