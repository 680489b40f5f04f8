// Rng: a small deterministic generator (xoshiro256**, seeded by splitmix64) whose output is
// the same on every platform and standard library — std::normal_distribution is not.
#pragma once

#include <cstdint>

namespace turnstyle {

class Rng {
 public:
  explicit Rng(std::uint64_t seed);

  std::uint64_t next_u64();
  /// Uniform in [0, 1).
  double uniform();
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi);
  /// Uniform integer in [0, n); n > 0.
  std::uint64_t below(std::uint64_t n);
  /// Standard normal (Box–Muller, both values used).
  double normal();

 private:
  std::uint64_t s_[4];
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace turnstyle
