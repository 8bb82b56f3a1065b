#include "contrail/core/format.hpp"

#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace contrail {

namespace {

// The shortest decimal of a double, computed exactly with 128-bit integers for
// the doubles that the trajectory files are made of (|v| in about [4.8e-7, 4.5e15],
// not a power of two); every other value goes to std::to_chars. The text is the
// same as std::to_chars(first, last, v) gives, character for character (the test
// tests/core/test_format.cpp compares the two on millions of doubles), at about
// a fifth of its cost: libstdc++'s general Ryu path was half of the instructions
// of `contrail run` (bench/RESULTS.md, sessions 14 and 22).
//
// The method, for v = m * 2^e2 (m the 53-bit significand, e2 in [-73, -1]):
//  1. Scale by 10^k, k = -floor(e2 log10 2), so that the double's spacing
//     scaled, w = 10^k 2^e2, lies in [1, 10) (the scale Schubfach's method
//     works at). With F = 10^k 2^e2 2^59 = 5^k 2^(59 + k + e2), an integer
//     below 2^63 for every such e2 (a table), v 10^k = 2m F / 2^60 exactly:
//     one 64 x 64-bit product, in units of 2^-60. The rounding interval, the
//     reals that read back as v, is v 10^k -/+ w / 2 = (2m F -/+ F) / 2^60:
//     the fixed shift by 60 gives its integer parts, and the low 60 bits say
//     exactly whether a bound is an integer. The interval is closed when m is
//     even (round-half-even reading), open when odd; its width w > 1 holds at
//     least one integer, and v 10^k = m w has 16 or 17 digits.
//  2. [lo, hi] are the integers in it. As w < 10, it holds at most one multiple
//     of ten. If it holds one, that is the only candidate with fewer digits, and
//     with its trailing zeros dropped it is the shortest (a shorter one still
//     would be a multiple of ten in [lo, hi] too, the same one).
//  3. Otherwise every candidate has the length of v 10^k, and the shortest
//     digits are the integer nearest to the exact scaled value (its floor and
//     the low bits decide, a tie to the even one), clamped into [lo, hi].
//  4. Fixed or scientific notation, whichever is shorter, fixed on a tie, as
//     std::to_chars does without a format.
//
// Which candidate wins and how many digits it has depend on the value's last
// digits, which no branch predictor can guess: steps 2 and 3 select without
// branches.
__extension__ using u128 = unsigned __int128;

constexpr std::array<std::uint64_t, 20> kPow10 = [] {
  std::array<std::uint64_t, 20> p{};
  p[0] = 1;
  for (std::size_t i = 1; i < p.size(); ++i) p[i] = p[i - 1] * 10;
  return p;
}();

constexpr char kDigitPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

// Writes the two digits of x < 100 at p.
inline void write_pair(char* p, std::uint32_t x) { std::memcpy(p, kDigitPairs + 2 * x, 2); }

#if !defined(__SSE2__)
// Writes the eight digits of x < 10^8 at p, two at a time without a division:
// y = x ceil(2^48 / 10^6) is x / 10^6 in 16.48 fixed point, too large by less
// than 1.1e-7, so its integer part is the first two digits; each step
// multiplies the fraction by 100 (exact in 64 bits) and the error by 100, which
// stays below the next pair's resolution (1e-4, 1e-2, 1) every time.
inline void write_eight(char* p, std::uint32_t x) {
  constexpr std::uint64_t kMask = (std::uint64_t{1} << 48) - 1;
  std::uint64_t y = std::uint64_t{x} * 281'474'977;
  write_pair(p, static_cast<std::uint32_t>(y >> 48));
  y = (y & kMask) * 100;
  write_pair(p + 2, static_cast<std::uint32_t>(y >> 48));
  y = (y & kMask) * 100;
  write_pair(p + 4, static_cast<std::uint32_t>(y >> 48));
  y = (y & kMask) * 100;
  write_pair(p + 6, static_cast<std::uint32_t>(y >> 48));
}

// Writes the 16 digits of hi and lo (each < 10^8) at p: two independent
// chains of eight.
inline void write_sixteen(char* p, std::uint32_t hi, std::uint32_t lo) {
  write_eight(p, hi);
  write_eight(p + 8, lo);
}
#else
// Writes the 16 digits of hi and lo (each < 10^8) at p, with SSE2 (in every
// x86-64 processor): the four groups of four digits (by exact multiply-shift
// divisions, x / 10^4 = x ceil(2^40 / 10^4) >> 40 for x < 10^8), each split in
// two 16-bit lanes into its two pairs (g / 100 = (g 5243) >> 19 for g < 10^4),
// each pair into its two digits (q / 10 = (q 103) >> 10 for q < 100), as the
// bytes of one store. The same digits as the scalar version's two chains of
// write_eight, in about half the instructions.
inline void write_sixteen(char* p, std::uint32_t hi, std::uint32_t lo) {
  const auto split = [](std::uint32_t x, std::uint32_t& a, std::uint32_t& b) {
    a = static_cast<std::uint32_t>((std::uint64_t{x} * 109'951'163) >> 40);
    b = x - a * 10'000;
  };
  std::uint32_t g0, g1, g2, g3;
  split(hi, g0, g1);
  split(lo, g2, g3);
  __m128i v = _mm_set_epi32(static_cast<int>(g3), static_cast<int>(g2), static_cast<int>(g1), static_cast<int>(g0));
  v = _mm_or_si128(v, _mm_slli_epi32(v, 16));  // each group in both 16-bit halves of its lane
  const __m128i hundreds = _mm_srli_epi16(_mm_mulhi_epu16(v, _mm_set1_epi16(5243)), 3);
  const __m128i rest = _mm_sub_epi16(v, _mm_mullo_epi16(hundreds, _mm_set1_epi16(100)));
  const __m128i low_half = _mm_set1_epi32(0xffff);
  const __m128i pairs = _mm_or_si128(_mm_and_si128(low_half, hundreds), _mm_andnot_si128(low_half, rest));
  const __m128i tens = _mm_srli_epi16(_mm_mullo_epi16(pairs, _mm_set1_epi16(103)), 10);
  const __m128i ones = _mm_sub_epi16(pairs, _mm_mullo_epi16(tens, _mm_set1_epi16(10)));
  const __m128i digits = _mm_or_si128(tens, _mm_slli_epi16(ones, 8));  // tens first in memory
  _mm_storeu_si128(reinterpret_cast<__m128i*>(p), _mm_add_epi8(digits, _mm_set1_epi8('0')));
}
#endif

// Writes the 17 digits of d < 10^17 at p, leading zeros included: the top
// digit, then the two groups of eight.
inline void write_seventeen(char* p, std::uint64_t d) {
  const std::uint64_t top = d / kPow10[16];
  p[0] = static_cast<char>('0' + top);
  d -= top * kPow10[16];
  const std::uint64_t hi = d / 100'000'000;
  write_sixteen(p + 1, static_cast<std::uint32_t>(hi), static_cast<std::uint32_t>(d - hi * 100'000'000));
}

// k = -floor(e2 log10 2), the decimal scale of step 1, by 78913 / 2^18 (log10 2
// to 6 digits; the shift of a negative number floors).
constexpr int decimal_scale(int e2) { return -((e2 * 78913) >> 18); }

// The binary exponents of the exact path: 5^k fits in 52 bits for k <= 22.
constexpr int kMinExponent = -73;
constexpr int kFixedPoint = 60;  // the scaled values' fraction bits

constexpr std::uint64_t pow5(int k) {
  std::uint64_t p = 1;
  for (int i = 0; i < k; ++i) p *= 5;
  return p;
}

// F(e2) = 5^k 2^(59 + k + e2) for e2 in [kMinExponent, -1], with k = decimal_scale(e2).
constexpr std::array<std::uint64_t, -kMinExponent> kScale = [] {
  std::array<std::uint64_t, -kMinExponent> f{};
  for (int e2 = kMinExponent; e2 <= -1; ++e2)
    f[static_cast<std::size_t>(e2 - kMinExponent)] = pow5(decimal_scale(e2))
                                                     << (kFixedPoint - 1 + decimal_scale(e2) + e2);
  return f;
}();

// The table is what step 1 needs: F = 5^k 2^shift without a bit lost, and
// in [2^59, 10 2^59), that is 10^k 2^e2 in [1, 10), for every exponent of the
// path; and the path cannot be extended downwards (5^23 needs 54 bits).
constexpr bool scale_is_exact() {
  for (int e2 = kMinExponent; e2 <= -1; ++e2) {
    const int k = decimal_scale(e2);
    const int shift = kFixedPoint - 1 + k + e2;
    if (k < 1 || k > 22 || shift < 0 || shift > 63) return false;
    const std::uint64_t f = kScale[static_cast<std::size_t>(e2 - kMinExponent)];
    if ((f >> shift) != pow5(k)) return false;
    if (f < (std::uint64_t{1} << (kFixedPoint - 1)) || f / 10 >= (std::uint64_t{1} << (kFixedPoint - 1))) return false;
  }
  return decimal_scale(kMinExponent - 1) > 22;
}
static_assert(scale_is_exact());

// The exact path for v = m 2^e2, v > 0 (m the significand with its hidden bit,
// not a power of two, e2 in [kMinExponent, -1]): writes the text at p, returns its end.
char* write_exact(char* p, std::uint64_t m, int e2) {
  // Step 1.
  const std::uint64_t f = kScale[static_cast<std::size_t>(e2 - kMinExponent)];
  constexpr std::uint64_t kFraction = (std::uint64_t{1} << kFixedPoint) - 1;
  const u128 scaled = u128{2 * m} * f;  // v 10^k in units of 2^-60 (below 2^117)
  const u128 upper = scaled + f;
  const u128 lower = scaled - f;
  // Steps 2 and 3: [lo, hi] lies in [10^15, 10^17), as v 10^k is in [m, 10 m).
  const bool open = (m & 1) != 0;
  const std::uint64_t hi =
      static_cast<std::uint64_t>(upper >> kFixedPoint) - ((static_cast<std::uint64_t>(upper) & kFraction) == 0 && open);
  const std::uint64_t lo =
      static_cast<std::uint64_t>(lower >> kFixedPoint) + ((static_cast<std::uint64_t>(lower) & kFraction) != 0 || open);
  const std::uint64_t tens = (lo + 9) / 10;  // the multiple of ten at or above lo, over ten
  const bool shorter = tens * 10 <= hi;
  const std::uint64_t vr = static_cast<std::uint64_t>(scaled >> kFixedPoint);  // floor(v 10^k)
  const std::uint64_t rem = static_cast<std::uint64_t>(scaled) & kFraction;
  constexpr std::uint64_t kHalf = std::uint64_t{1} << (kFixedPoint - 1);
  std::uint64_t nearest = vr + ((rem > kHalf) | ((rem == kHalf) & (vr & 1)));
  nearest = nearest < lo ? lo : nearest;
  nearest = nearest > hi ? hi : nearest;
  std::uint64_t c = shorter ? tens : nearest;  // in [10^14, 10^17): tens has 15 or 16 digits
  int n = 15 + static_cast<int>(c >= kPow10[15]) + static_cast<int>(c >= kPow10[16]);
  int exp10 = -decimal_scale(e2) + static_cast<int>(shorter);  // the text reads c 10^exp10
  // Only the shorter candidate can end in zeros (the nearest one is not a
  // multiple of ten, or it would be the shorter one), at most 15 of them:
  // dropped by 8, 4, 2 and 1 when there is one (rare but for round times).
  if (c % 10 == 0) {
    if (c % 100'000'000 == 0) c /= 100'000'000, n -= 8, exp10 += 8;
    if (c % 10'000 == 0) c /= 10'000, n -= 4, exp10 += 4;
    if (c % 100 == 0) c /= 100, n -= 2, exp10 += 2;
    if (c % 10 == 0) c /= 10, n -= 1, exp10 += 1;
  }
  // Step 4: c's n digits, at most 24 characters; the branches copy whole
  // fixed-size blocks (no calls for a few bytes), and the caller's room of
  // kMaxDoubleChars covers what they write past the text (at most 42 bytes from p).
  char digits[64];  // eight zeros, c's 17 digits with their leading zeros, then scratch the copies read
  std::memcpy(digits, "00000000", 8);
  write_seventeen(digits + 8, c);
  const char* s = digits + 25 - n;    // c's n significant digits, with at least 8 zeros before them
  const int sci_exp = exp10 + n - 1;  // in this range |sci_exp| <= 22: a two-digit exponent
  const int sci_len = n + (n > 1 ? 1 : 0) + 4;
  const int point = n + exp10;  // digits before the decimal point (at most 16: v < 2^52)
  const int fixed_len = exp10 >= 0 ? point : point > 0 ? n + 1 : 2 - exp10;
  if (fixed_len <= sci_len) {
    if (exp10 >= 0) {  // ddd000: at most 5 zeros (else scientific is shorter)
      std::memcpy(p, s, 24);
      std::memcpy(p + n, "00000000", 8);
      return p + fixed_len;
    }
    // ddd.ddd, or 0.000ddd read as ddd.ddd with the zeros before the digits
    // (at most 3 after the point, else scientific is shorter): one layout,
    // at most 16 digits before the point and 20 after it.
    const int zeros = point > 0 ? 0 : 1 - point;
    const char* d = s - zeros;
    const int before = point + zeros;
    std::memcpy(p, d, 16);
    p[before] = '.';
    std::memcpy(p + before + 1, d + before, 24);
    return p + fixed_len;
  }
  // d[.ddd]e(+|-)XX
  char* q = p;
  p[0] = s[0];
  if (n > 1) {
    p[1] = '.';
    std::memcpy(p + 2, s + 1, 16);
    q += n + 1;
  } else {
    q += 1;
  }
  const int abs_exp = sci_exp < 0 ? -sci_exp : sci_exp;
  q[0] = 'e';
  q[1] = sci_exp < 0 ? '-' : '+';
  write_pair(q + 2, static_cast<std::uint32_t>(abs_exp));
  return q + 4;
}

}  // namespace

std::string format_double(double v) {
  std::string s;
  append_double(s, v);
  return s;
}

char* format_double_to(char* first, double v) {
  const auto bits = std::bit_cast<std::uint64_t>(v);
  const std::uint64_t fraction = bits & ((std::uint64_t{1} << 52) - 1);
  const int e2 = (static_cast<int>(bits >> 52) & 0x7ff) - 1075;  // v = (2^52 + fraction) 2^e2 when normal
  // The exact path: not a power of two (an asymmetric rounding interval), and
  // an exponent of the table (normal numbers only: subnormals are far below).
  if (fraction != 0 && e2 < 0 && e2 >= kMinExponent) {
    *first = '-';  // kept only when v is negative (no branch on the sign)
    return write_exact(first + (bits >> 63), fraction | (std::uint64_t{1} << 52), e2);
  }
  if (std::isnan(v)) {
    std::memcpy(first, "nan", 3);
    return first + 3;
  }
  if (std::isinf(v)) {
    if (v > 0) {
      std::memcpy(first, "inf", 3);
      return first + 3;
    }
    std::memcpy(first, "-inf", 4);
    return first + 4;
  }
  return std::to_chars(first, first + kMaxDoubleChars, v).ptr;
}

void append_double(std::string& out, double v) {
  char buf[kMaxDoubleChars];
  char* end = format_double_to(buf, v);
  out.append(buf, end);
}

}  // namespace contrail
