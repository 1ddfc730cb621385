#include "drillsim/dem/error.hpp"

#include <cmath>
#include <sstream>

namespace drillsim::dem {

std::string parameter_message(const std::string& field, double value, const std::string& allowed,
                              const std::string& detail) {
  std::ostringstream os;
  os.precision(6);
  os << "dem: field '" << field << "' = " << value << " is out of range: allowed " << allowed;
  if (!detail.empty()) os << " (" << detail << ")";
  return os.str();
}

ParameterError::ParameterError(std::string field, double value, const std::string& allowed,
                               const std::string& detail, std::string key, std::optional<params::Range> range)
    : params::FieldError(parameter_message(field, value, allowed, detail), field, value, allowed, detail,
                         std::move(key), range) {}

void require_finite(const std::string& field, double value) {
  if (!std::isfinite(value)) throw ParameterError(field, value, "a finite number");
}
void require_positive(const std::string& field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) throw ParameterError(field, value, "> 0");
}
void require_non_negative(const std::string& field, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) throw ParameterError(field, value, ">= 0");
}
void require_range(const std::string& field, double value, double lo, double hi) {
  if (!(std::isfinite(value) && value >= lo && value <= hi)) {
    std::ostringstream os;
    os << "[" << lo << ", " << hi << "]";
    throw ParameterError(field, value, os.str());
  }
}

}  // namespace drillsim::dem
