#pragma once
// Parameter validation for the DEM library. Every check names the field, the value and the
// allowed range, so a case-file layer can pass the message straight to the user.
#include <stdexcept>
#include <string>

namespace drillsim::dem {

/// Out-of-thickness depth of the 2D model: every disk is a cylinder of this length [m].
inline constexpr double kDepth_m = 1.0;

/// Thrown for invalid parameters (negative radius, zero stiffness, strengths of the wrong sign,
/// Δt above the critical step, impossible porosity target, ...).
class ParameterError : public std::invalid_argument {
 public:
  ParameterError(std::string field, double value, const std::string& allowed,
                 const std::string& detail = {});
  const std::string& field() const { return field_; }
  double value() const { return value_; }
  const std::string& allowed() const { return allowed_; }  ///< "> 0", "[0, 1]", ...
  const std::string& detail() const { return detail_; }    ///< "" or why
  /// "allowed (detail)": what a case layer puts after its own field name.
  std::string allowed_text() const { return detail_.empty() ? allowed_ : allowed_ + " (" + detail_ + ")"; }

 private:
  std::string field_;
  double value_;
  std::string allowed_, detail_;
};

/// Message "dem: field 'bond.modulus_Pa' = -1 is out of range: allowed > 0 (detail)".
std::string parameter_message(const std::string& field, double value, const std::string& allowed,
                              const std::string& detail = {});

// Range checks used by every parameter struct's validate(); all throw ParameterError.
void require_positive(const std::string& field, double value);      ///< value > 0, finite
void require_non_negative(const std::string& field, double value);  ///< value ≥ 0, finite
void require_range(const std::string& field, double value, double lo, double hi);  ///< lo ≤ v ≤ hi
void require_finite(const std::string& field, double value);

}  // namespace drillsim::dem
