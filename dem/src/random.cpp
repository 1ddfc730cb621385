#include "drillsim/dem/random.hpp"

#include "drillsim/dem/error.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace drillsim::dem {

namespace {
std::uint64_t mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}
}  // namespace

std::uint64_t Rng::next() {
  s_ += 0x9E3779B97F4A7C15ULL;
  return mix(s_);
}

double Rng::uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

double Rng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double u1 = 1.0 - uniform();  // (0, 1]
  const double u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double a = 2.0 * std::numbers::pi * u2;
  spare_ = r * std::sin(a);
  has_spare_ = true;
  return r * std::cos(a);
}

std::uint64_t hash_pair(std::uint64_t seed, std::uint64_t a, std::uint64_t b) {
  return mix(mix(mix(seed + 0x632BE59BD9B4E019ULL) ^ a) + 0x9E3779B97F4A7C15ULL * (b + 1));
}

double Distribution::sample(Rng& rng) const {
  switch (kind) {
    case Kind::Constant: return mean;
    case Kind::Uniform: return mean + spread * (2.0 * rng.uniform() - 1.0);
    case Kind::Normal: {
      if (spread == 0.0) return mean;
      // Truncation by redrawing; validate_positive guarantees the window is > 0, so a draw
      // lands in it with probability ≥ 0.68 (cut ≥ 1).
      for (;;) {
        const double z = rng.normal();
        if (std::abs(z) <= cut_sd) {
          const double v = mean + spread * z;
          if (v > 0.0) return v;
        }
      }
    }
  }
  return mean;
}

double Distribution::min_value() const {
  switch (kind) {
    case Kind::Constant: return mean;
    case Kind::Uniform: return mean - spread;
    case Kind::Normal: return mean - cut_sd * spread;
  }
  return mean;
}

double Distribution::max_value() const {
  switch (kind) {
    case Kind::Constant: return mean;
    case Kind::Uniform: return mean + spread;
    case Kind::Normal: return mean + cut_sd * spread;
  }
  return mean;
}

void Distribution::validate_positive(const std::string& field) const {
  require_positive(field + ".mean", mean);
  require_non_negative(field + ".spread", spread);
  if (kind == Kind::Normal) require_range(field + ".cut_sd", cut_sd, 1.0, 10.0);
  if (!(min_value() > 0.0))
    throw ParameterError(field + ".spread", spread, "< mean" + std::string(kind == Kind::Normal ? "/cut_sd" : ""),
                         "every draw must be > 0; smallest draw would be " + std::to_string(min_value()));
}

}  // namespace drillsim::dem
