#pragma once
// Seeded, portable random numbers (the standard library's distributions are
// implementation-defined, so specimens would differ between compilers) and the per-quantity
// distributions of Table 1 ("mean ± spread").
#include <cstdint>
#include <string>

namespace drillsim::dem {

/// splitmix64: a small, well-mixed 64-bit generator; also used as a hash so that per-contact
/// draws depend only on (seed, i, j) and not on the order (or thread) in which they are made.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next();
  double uniform();          ///< in [0, 1)
  double normal();           ///< standard normal (Box–Muller, both values used)
 private:
  std::uint64_t s_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

/// Stateless hash of (seed, a, b) → 64 bits, for order-independent per-pair draws.
std::uint64_t hash_pair(std::uint64_t seed, std::uint64_t a, std::uint64_t b);

/// A scalar quantity "mean ± spread".
///  - Constant: always mean.
///  - Uniform: uniform on [mean − spread, mean + spread] (spread = half-width).
///  - Normal: mean, standard deviation = spread, truncated to [mean − cut·sd, mean + cut·sd]
///    and to values > 0 by redrawing (cut = 3 by default).
struct Distribution {
  enum class Kind { Constant, Uniform, Normal };
  Kind kind = Kind::Constant;
  double mean = 0.0;
  double spread = 0.0;
  double cut_sd = 3.0;

  static Distribution constant(double v) { return {Kind::Constant, v, 0.0, 3.0}; }
  static Distribution uniform(double mean, double half_width) { return {Kind::Uniform, mean, half_width, 3.0}; }
  static Distribution normal(double mean, double sd, double cut = 3.0) { return {Kind::Normal, mean, sd, cut}; }

  double sample(Rng& rng) const;
  double min_value() const;  ///< smallest value a draw can take
  double max_value() const;  ///< largest value a draw can take
  /// Throws ParameterError unless every draw is > 0 (field names the quantity).
  void validate_positive(const std::string& field) const;
};

}  // namespace drillsim::dem
