#pragma once
/// @file
/// The one random-number policy of every study: SplitMix64 (Steele, Lea and
/// Flood, 2014), fully specified here, so that draws are identical on every
/// platform and standard library (std::uniform_real_distribution is not).
/// A study with seed s gives its item k (a Monte Carlo sample, a certificate's
/// region sample) the stream stream_state(s, k): any item can be redrawn alone,
/// a study can be split into index ranges, and results do not depend on the
/// number of threads.

#include <cmath>
#include <cstdint>
#include <numbers>

namespace contrail {

/// The SplitMix64 mixer: a bijection of 64-bit words that turns consecutive
/// integers into well-spread seeds.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// The initial state of item `index`'s stream in a study seeded with `seed`.
constexpr std::uint64_t stream_state(std::uint64_t seed, std::uint64_t index) {
  return splitmix64(seed ^ splitmix64(index));
}

/// A stream of numbers from one state (SplitMix64 of a counter).
class RandomStream {
 public:
  explicit RandomStream(std::uint64_t state) : s_(state) {}
  /// Uniform on [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform on [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal (Box-Muller, one value per two uniforms).
  double normal() {
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  /// The next raw 64-bit word.
  std::uint64_t next() { return splitmix64(s_++ * 0x9e3779b97f4a7c15ULL + 1); }

 private:
  std::uint64_t s_;
};

}  // namespace contrail
