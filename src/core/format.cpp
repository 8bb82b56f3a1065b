#include "contrail/core/format.hpp"

#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace contrail {

namespace {

// The shortest decimal of a double, computed exactly with 128-bit integers for
// the doubles that the trajectory files are made of (|v| in about [4.8e-7, 4.5e15],
// not a power of two); every other value goes to std::to_chars. The text is the
// same as std::to_chars(first, last, v) gives, character for character (the test
// tests/core/test_format.cpp compares the two on millions of doubles), at about
// a fifth of its cost: libstdc++'s general Ryu path was half of the instructions
// of `contrail run` (bench/RESULTS.md, session 14).
//
// The method, for v = m * 2^e2 (m the 53-bit significand, e2 < 0):
//  1. Scale by 10^k, k = -floor(e2 log10 2), so that the double's spacing
//     scaled, w = 10^k 2^e2, lies in [1, 10) (the scale Schubfach's method
//     works at). The rounding interval, the reals that read back as v, is
//     (2m -/+ 1) 2^(e2-1), which scaled is (2m -/+ 1) 10^k / 2^s with s = 1 - e2:
//     both numerators fit in 128 bits for k <= 22, and the division by 2^s is a
//     shift whose remainder says exactly whether a bound is an integer. The
//     interval is closed when m is even (round-half-even reading), open when
//     odd; its width w > 1 holds at least one integer, and v 10^k = m w has 16
//     or 17 digits.
//  2. [lo, hi] are the integers in it. As w < 10, it holds at most one multiple
//     of ten. If it holds one, that is the only candidate with fewer digits, and
//     with its trailing zeros dropped it is the shortest (a shorter one still
//     would be a multiple of ten in [lo, hi] too, the same one).
//  3. Otherwise every candidate has the length of v 10^k, and the shortest
//     digits are the integer nearest to the exact scaled value (its floor and
//     the shift's remainder decide, a tie to the even one), clamped into
//     [lo, hi].
//  4. Fixed or scientific notation, whichever is shorter, fixed on a tie, as
//     std::to_chars does without a format.
__extension__ using u128 = unsigned __int128;

constexpr std::array<u128, 23> kPow10 = [] {
  std::array<u128, 23> p{};
  p[0] = 1;
  for (std::size_t i = 1; i < p.size(); ++i) p[i] = p[i - 1] * 10;
  return p;
}();

constexpr char kDigitPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

constexpr std::array<std::uint64_t, 20> kPow10u64 = [] {
  std::array<std::uint64_t, 20> p{};
  p[0] = 1;
  for (std::size_t i = 1; i < p.size(); ++i) p[i] = p[i - 1] * 10;
  return p;
}();

// Writes the two digits of x < 100 at p.
inline void write_pair(char* p, std::uint32_t x) { std::memcpy(p, kDigitPairs + 2 * x, 2); }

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

// Writes the 16 digits of d < 10^16 at p, leading zeros included: two
// independent chains of eight.
inline void write_sixteen(char* p, std::uint64_t d) {
  const std::uint64_t hi = d / 100'000'000;
  write_eight(p, static_cast<std::uint32_t>(hi));
  write_eight(p + 8, static_cast<std::uint32_t>(d - hi * 100'000'000));
}

// Writes the n decimal digits of d (d < 10^n, n <= 19) ending just before `end`.
// Most numbers of a trajectory have 16 or 17 digits: those without a loop;
// the others eight at a time, then what is left.
void write_digits(char* end, std::uint64_t d, int n) {
  if (n == 16) return write_sixteen(end - 16, d);
  if (n == 17) {
    const std::uint64_t top = d / 10'000'000'000'000'000;  // d < 10^17: one digit
    end[-17] = static_cast<char>('0' + top);
    return write_sixteen(end - 16, d - top * 10'000'000'000'000'000);
  }
  while (n >= 8) {
    const std::uint64_t hi = d / 100'000'000;
    end -= 8;
    write_eight(end, static_cast<std::uint32_t>(d - hi * 100'000'000));
    d = hi;
    n -= 8;
  }
  auto x = static_cast<std::uint32_t>(d);
  while (n >= 2) {
    const std::uint32_t q = x / 100;
    end -= 2;
    write_pair(end, x - q * 100);
    x = q;
    n -= 2;
  }
  if (n == 1) *--end = static_cast<char>('0' + x);
}

// k = -floor(e2 log10 2), the decimal scale of step 1, by 78913 / 2^18 (log10 2
// to 6 digits; the shift of a negative number floors).
constexpr int decimal_scale(int e2) { return -((e2 * 78913) >> 18); }

// The lowest binary exponent whose scale has 10^k in kPow10 (k <= 22).
constexpr int kMinExponent = -73;

// The estimate is exact over the whole exact path: 10^k 2^e2 in [1, 10), that
// is 2^-e2 <= 10^k < 10 2^-e2, for every e2 in [kMinExponent, -1].
constexpr bool scale_is_exact() {
  for (int e2 = kMinExponent; e2 <= -1; ++e2) {
    const int k = decimal_scale(e2);
    if (k < 0 || k >= static_cast<int>(kPow10.size())) return false;
    const u128 unit = u128{1} << -e2;
    if (kPow10[static_cast<std::size_t>(k)] < unit || kPow10[static_cast<std::size_t>(k)] >= 10 * unit) return false;
  }
  return decimal_scale(kMinExponent - 1) >= static_cast<int>(kPow10.size());  // and kMinExponent is the lowest
}
static_assert(scale_is_exact());

// Steps 1-3: the shortest digits c (n of them) and the exponent so that the text
// reads c * 10^exp10. False when v (positive, finite) is outside the exact range.
bool shortest_decimal(double v, std::uint64_t& c, int& n, int& exp10) {
  const auto bits = std::bit_cast<std::uint64_t>(v);
  const std::uint64_t fraction = bits & ((std::uint64_t{1} << 52) - 1);
  const int biased = static_cast<int>(bits >> 52) & 0x7ff;
  if (biased == 0 || fraction == 0) return false;  // subnormal, or a power of two (asymmetric interval)
  const std::uint64_t m = fraction | (std::uint64_t{1} << 52);
  const int e2 = biased - 1075;  // v = m 2^e2
  if (e2 >= 0 || e2 < kMinExponent) return false;
  const int k = decimal_scale(e2);
  const int s = 1 - e2;
  const u128 p10 = kPow10[static_cast<std::size_t>(k)];
  const u128 mask = (u128{1} << s) - 1;
  const u128 exact = u128{2 * m} * p10;  // v 10^k = exact / 2^s
  const u128 upper = exact + p10;
  const u128 lower = exact - p10;
  const bool closed = (m & 1) == 0;
  std::uint64_t hi = static_cast<std::uint64_t>(upper >> s);
  if ((upper & mask) == 0 && !closed) --hi;
  std::uint64_t lo = static_cast<std::uint64_t>(lower >> s);
  if ((lower & mask) != 0 || !closed) ++lo;
  exp10 = -k;
  const std::uint64_t tens = (lo + 9) / 10;  // the multiple of ten at or above lo, over ten
  // v 10^k is in [m, 10 m), so [lo, hi] lies in [10^15, 10^17): 16 or 17 digits.
  if (tens * 10 <= hi) {
    c = tens;
    n = tens * 10 >= kPow10u64[16] ? 16 : 15;
    ++exp10;
    while (c % 10 == 0) {  // c > 0: lo > 10^15
      c /= 10;
      --n;
      ++exp10;
    }
  } else {
    const std::uint64_t vr = static_cast<std::uint64_t>(exact >> s);  // floor(v 10^k)
    const u128 rem = exact & mask;
    const u128 half = u128{1} << (s - 1);
    const bool up = rem > half || (rem == half && (vr & 1) != 0);
    c = vr + (up ? 1 : 0);
    if (c < lo) c = lo;
    if (c > hi) c = hi;
    n = c >= kPow10u64[16] ? 17 : 16;
  }
  return true;
}

// Step 4: c (n digits) * 10^exp10 as text at `p` (at most 24 characters); returns the end.
char* write_shortest(char* p, std::uint64_t c, int n, int exp10) {
  const int sci_exp = exp10 + n - 1;
  const int abs_sci = sci_exp < 0 ? -sci_exp : sci_exp;
  const int exp_digits = abs_sci >= 100 ? 3 : 2;
  const int sci_len = n + (n > 1 ? 1 : 0) + 2 + exp_digits;
  int fixed_len = 0;
  if (exp10 >= 0) {
    fixed_len = n + exp10;
  } else if (-exp10 < n) {
    fixed_len = n + 1;
  } else {
    fixed_len = 2 - exp10;
  }
  // The branches write whole fixed-size blocks (no calls for a few bytes):
  // the caller's room of kMaxDoubleChars covers what they write past the text.
  if (fixed_len <= sci_len) {
    if (exp10 >= 0) {  // ddd000: at most 5 zeros (else scientific is shorter)
      write_digits(p + n, c, n);
      std::memcpy(p + n, "00000000", 8);
    } else if (-exp10 < n) {  // ddd.ddd: at most 16 integer and 17 fraction digits here
      const int int_digits = n + exp10;
      char digits[48];
      write_digits(digits + n, c, n);
      std::memcpy(p, digits, 16);
      p[int_digits] = '.';
      std::memcpy(p + int_digits + 1, digits + int_digits, 24);
    } else {  // 0.000ddd: at most 3 zeros (else scientific is shorter)
      std::memcpy(p, "0.0000", 6);
      write_digits(p + fixed_len, c, n);
    }
    return p + fixed_len;
  }
  // d[.ddd]e(+|-)XX
  write_digits(p + 1 + n, c, n);
  char* q = p;
  if (n > 1) {
    p[0] = p[1];
    p[1] = '.';
    q += n + 1;
  } else {
    p[0] = p[1];
    q += 1;
  }
  *q++ = 'e';
  *q++ = sci_exp < 0 ? '-' : '+';
  if (exp_digits == 2) {
    write_pair(q, static_cast<std::uint32_t>(abs_sci));
    return q + 2;
  }
  q[0] = static_cast<char>('0' + abs_sci / 100);
  write_pair(q + 1, static_cast<std::uint32_t>(abs_sci % 100));
  return q + 3;
}

}  // namespace

std::string format_double(double v) {
  std::string s;
  append_double(s, v);
  return s;
}

char* format_double_to(char* first, double v) {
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
  std::uint64_t c = 0;
  int n = 0;
  int exp10 = 0;
  if (shortest_decimal(std::fabs(v), c, n, exp10)) {
    char* p = first;
    if (v < 0) *p++ = '-';
    return write_shortest(p, c, n, exp10);
  }
  return std::to_chars(first, first + kMaxDoubleChars, v).ptr;
}

void append_double(std::string& out, double v) {
  char buf[kMaxDoubleChars];
  char* end = format_double_to(buf, v);
  out.append(buf, end);
}

}  // namespace contrail
