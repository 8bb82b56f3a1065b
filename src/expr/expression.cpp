#include "contrail/expr/expression.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <numbers>

#include "contrail/core/error.hpp"

namespace contrail {

// ---------------------------------------------------------------------------
// One recursive-descent parser reads the source into a tree of nodes; the tree
// gives both evaluations: a flat postfix program over doubles (eval()) and,
// when every construct in it has one, the interval extension (enclose()). The
// grammar, lowest precedence first (the precedence of the muParser 2.3.3
// grammar that contrail used before, so that every scenario written for it
// reads the same):
//
//   ternary := or ('?' ternary ':' ternary)?      right-associative
//   or      := and ('||' and)*
//   and     := compare ('&&' compare)*
//   compare := sum (('<' | '>' | '<=' | '>=' | '==' | '!=') sum)*
//   sum     := product (('+' | '-') product)*
//   product := signed (('*' | '/') signed)*
//   signed  := ('-' | '+') signed | power       a sign binds looser than ^: -2^2 = -4
//   power   := primary ('^' signed)?             right-associative, the exponent may
//                                                carry a sign: 2^-2^2 = 2^(-(2^2))
//   primary := number | name | name '(' ternary (',' ternary)* ')' | '(' ternary ')'
//
// (A sign binds as tightly as * and /, but -(a*b) = (-a)*b exactly, so binding
// it to the factor alone gives the same values.) Comparisons, && and || give 1
// or 0 (a nonzero operand, NaN included, is true, also for && and ||, whose
// operands muParser truncated to integers: 0.5 && 1 is 1 here, 0 there);
// `c ? a : b` is a when c is nonzero. min and max are NaN when an argument is
// (muParser's were not always: max(1, 0/0) was 1), as their interval
// extension is: a value outside an argument's domain never hides behind a
// finite one that the enclosure of a box would not hold. Numbers are decimal (`1`, `.5`, `2.`, `1e-3`); names are
// letters, digits and `_`, not starting with a digit.

namespace {

// clang-format off
enum class Op : std::uint8_t {
  // With an interval extension:
  kConst, kVar, kNeg, kAdd, kSub, kMul, kDiv, kPowInt, kPow, kFn, kMin, kMax, kSum, kAvg,
  // Without one:
  kLess, kGreater, kLessEq, kGreaterEq, kEqual, kNotEqual, kAnd, kOr, kIf, kAtan2
};
enum class Fn : std::uint8_t {
  // With an interval extension:
  kSin, kCos, kTan, kExp, kLog, kLog2, kLog10, kSqrt, kAbs, kTanh, kSinh, kCosh, kAtan, kAsin, kAcos,
  // Without one:
  kAsinh, kAcosh, kAtanh, kRint, kSign
};
// clang-format on

struct Node {
  Op op = Op::kConst;
  Interval c;        // kConst: the literal's exact decimal value (a point, or one ulp each way)
  double v = 0.0;    // kConst: the literal's double
  int index = 0;     // kVar: the variable; kPowInt: the exponent
  Fn fn = Fn::kSin;  // kFn
  std::vector<int> args;
  int depth = 1;  // of the subtree (the interval evaluation recurses this deep)
};

/// The deepest nesting of the source that the parser (recursive) reads:
/// parentheses, function arguments, ?: branches, signs and exponents, each a
/// level. Deeper sources are refused (a usage error) rather than risk the stack.
constexpr int kMaxNesting = 500;
/// The deepest tree the interval evaluation (recursive) takes: deeper ones
/// (t+t+...+t with 500 terms) evaluate as doubles but get no interval extension.
constexpr int kMaxDepth = 500;

struct FnName {
  const char* name;
  Fn fn;
};
constexpr FnName kFunctions[] = {
    {"sin", Fn::kSin},   {"cos", Fn::kCos},     {"tan", Fn::kTan},     {"exp", Fn::kExp},     {"log", Fn::kLog},
    {"ln", Fn::kLog},    {"log2", Fn::kLog2},   {"log10", Fn::kLog10}, {"sqrt", Fn::kSqrt},   {"abs", Fn::kAbs},
    {"tanh", Fn::kTanh}, {"sinh", Fn::kSinh},   {"cosh", Fn::kCosh},   {"atan", Fn::kAtan},   {"asin", Fn::kAsin},
    {"acos", Fn::kAcos}, {"asinh", Fn::kAsinh}, {"acosh", Fn::kAcosh}, {"atanh", Fn::kAtanh}, {"rint", Fn::kRint},
    {"sign", Fn::kSign}};

bool has_extension(Fn fn) { return fn < Fn::kAsinh; }

/// The double value of fn at x. rint rounds halves up (floor(x + 0.5)) and
/// sign(0) = sign(NaN) = 0, as the expressions of earlier contrail versions did.
double apply_double(Fn fn, double x) {
  switch (fn) {
    case Fn::kSin:
      return std::sin(x);
    case Fn::kCos:
      return std::cos(x);
    case Fn::kTan:
      return std::tan(x);
    case Fn::kExp:
      return std::exp(x);
    case Fn::kLog:
      return std::log(x);
    case Fn::kLog2:
      return std::log2(x);
    case Fn::kLog10:
      return std::log10(x);
    case Fn::kSqrt:
      return std::sqrt(x);
    case Fn::kAbs:
      return std::fabs(x);
    case Fn::kTanh:
      return std::tanh(x);
    case Fn::kSinh:
      return std::sinh(x);
    case Fn::kCosh:
      return std::cosh(x);
    case Fn::kAtan:
      return std::atan(x);
    case Fn::kAsin:
      return std::asin(x);
    case Fn::kAcos:
      return std::acos(x);
    case Fn::kAsinh:
      return std::asinh(x);
    case Fn::kAcosh:
      return std::acosh(x);
    case Fn::kAtanh:
      return std::atanh(x);
    case Fn::kRint:
      return std::floor(x + 0.5);
    case Fn::kSign:
      return x < 0.0 ? -1.0 : x > 0.0 ? 1.0 : 0.0;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

constexpr double kPi = 3.141592653589793;  // the double below pi

/// f over [lo, hi] for an f increasing there, from libm's values (< 1 ulp off,
/// as glibc documents for these functions) widened by two down()/up() steps.
template <class F>
Interval increasing(double lo, double hi, F f) {
  using namespace interval_detail;
  return {down(down(f(lo))), up(up(f(hi)))};
}

/// tan: increasing between its poles pi/2 + k pi; unbounded when a pole may lie in `a`.
Interval interval_tan(const Interval& a) {
  if (a.is_nan()) return Interval::nan();
  if (!a.is_finite() || a.hi - a.lo >= kPi) return Interval::entire();
  const double margin = 1e-12 * std::max(1.0, a.mag());  // as interval.hpp's may_contain_phase
  const double k = std::ceil((a.lo - 0.5 * kPi - margin) / kPi);
  if (0.5 * kPi + k * kPi <= a.hi + margin) return Interval::entire();
  return increasing(a.lo, a.hi, [](double x) { return std::tan(x); });
}

/// asin, acos over the part of `a` in [-1, 1] (as sqrt over the part >= 0); NaN when none is.
Interval interval_asin(const Interval& a) {
  if (a.is_nan() || a.lo > 1.0 || a.hi < -1.0) return Interval::nan();
  return increasing(std::max(a.lo, -1.0), std::min(a.hi, 1.0), [](double x) { return std::asin(x); });
}
Interval interval_acos(const Interval& a) {
  if (a.is_nan() || a.lo > 1.0 || a.hi < -1.0) return Interval::nan();
  using namespace interval_detail;
  return {std::max(0.0, down(down(std::acos(std::min(a.hi, 1.0))))), up(up(std::acos(std::max(a.lo, -1.0))))};
}

/// sinh x = (e^x - e^-x) / 2 is increasing: its enclosures at the endpoints (in interval arithmetic).
Interval interval_sinh(const Interval& a) {
  if (a.is_nan()) return Interval::nan();
  const auto at = [](double x) { return (exp(Interval(x)) - exp(Interval(-x))) / 2.0; };
  return {at(a.lo).lo, at(a.hi).hi};
}
/// cosh x = (e^x + e^-x) / 2 is increasing in |x| and >= 1.
Interval interval_cosh(const Interval& a) {
  if (a.is_nan()) return Interval::nan();
  const Interval m = abs(a);
  const auto at = [](double x) { return (exp(Interval(x)) + exp(Interval(-x))) / 2.0; };
  return {std::max(1.0, at(m.lo).lo), at(m.hi).hi};
}

/// x^y for x >= 0 (0^y: 0 for y > 0, 1 for y = 0, inf for y < 0): exp(y log x).
Interval real_pow(const Interval& x, const Interval& y) {
  if (x.hi == 0.0) return y.lo > 0.0 ? Interval(0.0) : Interval(0.0, interval_detail::kInf);
  return exp(y * log(x));
}

/// x^y as std::pow: an integer power when y is one integer, exp(y log x) for x >= 0;
/// a base below 0 with a non-integer exponent is NaN (unbounded when y may be an integer).
Interval interval_pow(const Interval& x, const Interval& y) {
  if (x.is_nan() || y.is_nan()) return Interval::nan();
  if (y.lo == y.hi && y.lo == std::floor(y.lo) && std::isfinite(y.lo)) {
    if (std::abs(y.lo) <= 0x1p30) return pow(x, static_cast<int>(y.lo));
    if (x.lo >= 0.0) return real_pow(x, y);
    if (std::fmod(y.lo, 2.0) == 0.0) return real_pow(abs(x), y);  // even: |x|^y
    return Interval::entire();
  }
  if (x.lo >= 0.0) return real_pow(x, y);
  if (x.hi < 0.0 && std::floor(y.hi) < y.lo) return Interval::nan();  // no integer in y: NaN everywhere
  return Interval::entire();
}

Interval interval_min(const Interval& a, const Interval& b) {
  if (a.is_nan() || b.is_nan()) return Interval::nan();
  return {std::min(a.lo, b.lo), std::min(a.hi, b.hi)};
}
Interval interval_max(const Interval& a, const Interval& b) {
  if (a.is_nan() || b.is_nan()) return Interval::nan();
  return {std::max(a.lo, b.lo), std::max(a.hi, b.hi)};
}

Interval apply(Fn fn, const Interval& a) {
  switch (fn) {
    case Fn::kSin:
      return sin(a);
    case Fn::kCos:
      return cos(a);
    case Fn::kTan:
      return interval_tan(a);
    case Fn::kExp:
      return exp(a);
    case Fn::kLog:
      return log(a);
    case Fn::kLog2:
      return log(a) / log(Interval(2.0));
    case Fn::kLog10:
      return log(a) / log(Interval(10.0));
    case Fn::kSqrt:
      return sqrt(a);
    case Fn::kAbs:
      return abs(a);
    case Fn::kTanh:
      return tanh(a);
    case Fn::kSinh:
      return interval_sinh(a);
    case Fn::kCosh:
      return interval_cosh(a);
    case Fn::kAtan:
      if (a.is_nan()) return Interval::nan();
      return increasing(a.lo, a.hi, [](double x) { return std::atan(x); });
    case Fn::kAsin:
      return interval_asin(a);
    case Fn::kAcos:
      return interval_acos(a);
    case Fn::kAsinh:
    case Fn::kAcosh:
    case Fn::kAtanh:
    case Fn::kRint:
    case Fn::kSign:
      break;  // no interval extension: the parser never builds these into an enclosure
  }
  return Interval::nan();
}

/// The decimal literal s as an interval: the point of its double when that is
/// exact (m 10^e with m 5^-e an integer for e < 0, or an integer below 2^53),
/// else the double widened by one step each way (from_chars rounds to nearest).
Interval literal(const std::string& s, double v) {
  std::uint64_t m = 0;
  int e = 0, digits = 0;
  bool fraction = false;
  std::size_t i = 0;
  for (; i < s.size() && (std::isdigit(static_cast<unsigned char>(s[i])) || s[i] == '.'); ++i) {
    if (s[i] == '.') {
      fraction = true;
      continue;
    }
    if (m == 0 && s[i] == '0') {
      if (fraction) --e;
      continue;
    }
    if (++digits > 17) return {interval_detail::down(v), interval_detail::up(v)};
    m = 10 * m + static_cast<std::uint64_t>(s[i] - '0');
    if (fraction) --e;
  }
  bool exact = m == 0;
  if (!exact) {
    // The exponent after 'e' / 'E' (clamped: with v finite and nonzero, it is a few hundred at most).
    if (i < s.size()) e += static_cast<int>(std::clamp(std::strtol(s.c_str() + i + 1, nullptr, 10), -9999L, 9999L));
    while (m % 10 == 0) m /= 10, ++e;
    if (e >= 0) {
      exact = v == std::floor(v) && std::abs(v) <= 0x1p53;
    } else if (e >= -22) {
      std::uint64_t p5 = 1;
      for (int k = 0; k < -e; ++k) p5 *= 5;
      exact = m % p5 == 0 && m / p5 <= (std::uint64_t{1} << 53) && v != 0.0 && std::isnormal(v);
    }
  }
  if (exact) return Interval(v);
  return {interval_detail::down(v), interval_detail::up(v)};
}

/// A source the parser refuses: why, with the position (1-based) where it applies.
struct ParseError {
  std::string why;
};

class Parser {
 public:
  Parser(const std::string& source, const std::vector<std::string>& variables, std::vector<Node>& nodes)
      : s_(source), variables_(variables), nodes_(nodes) {}

  int parse() {
    skip_space();
    if (pos_ >= s_.size()) throw ParseError{"the expression is empty"};
    const int root = ternary();
    skip_space();
    if (pos_ < s_.size()) unexpected();
    return root;
  }
  /// The first construct without an interval extension, as the note; empty when there is none.
  const std::string& note() const { return note_; }

 private:
  int ternary() {
    enter();
    int r = logical_or();
    skip_space();
    if (peek() == '?') {
      const std::size_t question = pos_++;
      no_extension("uses '?', which has no interval extension");
      const int a = ternary();
      skip_space();
      if (peek() != ':')
        throw ParseError{std::string("the '?' at position ").append(position(question)).append(" has no ':'")};
      ++pos_;
      const int b = ternary();
      r = node(Op::kIf, {r, a, b});
    }
    --nesting_;
    return r;
  }
  int logical_or() {
    int lhs = logical_and();
    for (;;) {
      skip_space();
      if (!take("||")) return lhs;
      no_extension("uses '||', which has no interval extension");
      lhs = node(Op::kOr, {lhs, logical_and()});
    }
  }
  int logical_and() {
    int lhs = compare();
    for (;;) {
      skip_space();
      if (!take("&&")) return lhs;
      no_extension("uses '&&', which has no interval extension");
      lhs = node(Op::kAnd, {lhs, compare()});
    }
  }
  int compare() {
    static constexpr std::pair<const char*, Op> kCompare[] = {{"<=", Op::kLessEq}, {">=", Op::kGreaterEq},
                                                              {"==", Op::kEqual},  {"!=", Op::kNotEqual},
                                                              {"<", Op::kLess},    {">", Op::kGreater}};
    int lhs = sum();
    for (;;) {
      skip_space();
      const std::pair<const char*, Op>* found = nullptr;
      for (const auto& c : kCompare) {
        if (take(c.first)) {
          found = &c;
          break;
        }
      }
      if (!found) return lhs;
      no_extension(std::string("uses '").append(found->first).append("', which has no interval extension"));
      lhs = node(found->second, {lhs, sum()});
    }
  }
  int sum() {
    int lhs = product();
    for (;;) {
      skip_space();
      if (peek() != '+' && peek() != '-') return lhs;
      const Op op = s_[pos_++] == '+' ? Op::kAdd : Op::kSub;
      lhs = node(op, {lhs, product()});
    }
  }
  int product() {
    int lhs = signed_factor();
    for (;;) {
      skip_space();
      if (peek() != '*' && peek() != '/') return lhs;
      const Op op = s_[pos_++] == '*' ? Op::kMul : Op::kDiv;
      lhs = node(op, {lhs, signed_factor()});
    }
  }
  int signed_factor() {
    skip_space();
    int r = 0;
    if (peek() == '+') {
      ++pos_;
      enter();
      r = signed_factor();
      --nesting_;
    } else if (peek() == '-') {
      ++pos_;
      enter();
      r = signed_factor();
      --nesting_;
      Node& a = nodes_[static_cast<std::size_t>(r)];
      if (a.op == Op::kConst) {  // a negative literal: exact (the node is this sign's alone)
        a.c = -a.c;
        a.v = -a.v;
      } else {
        r = node(Op::kNeg, {r});
      }
    } else {
      r = power();
    }
    return r;
  }
  int power() {
    const int base = primary();
    skip_space();
    if (peek() != '^') return base;
    ++pos_;
    enter();
    const int exponent = signed_factor();  // right-associative: 2^3^2 = 2^9
    --nesting_;
    const Node& ex = nodes_[static_cast<std::size_t>(exponent)];
    if (ex.op == Op::kConst && ex.c.lo == ex.c.hi && ex.v == std::floor(ex.v) && std::abs(ex.v) <= 0x1p30) {
      const int power = static_cast<int>(ex.v);  // read before node() grows nodes_ (ex dangles then)
      const int r = node(Op::kPowInt, {base});   // an integer literal: pow(Interval, int)
      nodes_[static_cast<std::size_t>(r)].index = power;
      return r;
    }
    return node(Op::kPow, {base, exponent});
  }
  int primary() {
    skip_space();
    const char c = peek();
    if (c == '(') {
      const std::size_t open = pos_++;
      const int inner = ternary();
      skip_space();
      if (peek() != ')') {
        if (pos_ < s_.size()) unexpected();
        throw ParseError{std::string("the '(' at position ").append(position(open)).append(" is never closed")};
      }
      ++pos_;
      return inner;
    }
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') return number();
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') return name();
    if (pos_ >= s_.size()) throw ParseError{"the expression ends where a value was expected"};
    unexpected();
  }
  int number() {
    const std::size_t start = pos_;
    while (pos_ < s_.size() && (std::isdigit(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '.')) ++pos_;
    if (pos_ < s_.size() && (s_[pos_] == 'e' || s_[pos_] == 'E')) {
      std::size_t p = pos_ + 1;
      if (p < s_.size() && (s_[p] == '+' || s_[p] == '-')) ++p;
      if (p < s_.size() && std::isdigit(static_cast<unsigned char>(s_[p]))) {
        while (p < s_.size() && std::isdigit(static_cast<unsigned char>(s_[p]))) ++p;
        pos_ = p;
      }
    }
    const std::string text = s_.substr(start, pos_ - start);
    double v = 0.0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (ec == std::errc::result_out_of_range)
      throw ParseError{std::string("the number '")
                           .append(text)
                           .append("' at position ")
                           .append(position(start))
                           .append(" is out of the range of doubles")};
    if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v))
      throw ParseError{
          std::string("cannot read the number '").append(text).append("' at position ").append(position(start))};
    Node n;
    n.c = literal(text, v);
    n.v = v;
    return add(std::move(n));
  }
  int name() {
    const std::size_t start = pos_;
    while (pos_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_')) ++pos_;
    const std::string id = s_.substr(start, pos_ - start);
    skip_space();
    const bool call_syntax = peek() == '(';
    for (std::size_t i = 0; i < variables_.size(); ++i) {
      if (variables_[i] == id) {
        if (call_syntax) not_a_function(id, start);
        Node n;
        n.op = Op::kVar;
        n.index = static_cast<int>(i);
        return add(std::move(n));
      }
    }
    // pi and e, and the spellings _pi and _e (muParser's names for them): the doubles nearest.
    const double constant = id == "pi" || id == "_pi" ? std::numbers::pi
                            : id == "e" || id == "_e" ? std::numbers::e
                                                      : std::numeric_limits<double>::quiet_NaN();
    if (!std::isnan(constant)) {
      if (call_syntax) not_a_function(id, start);
      Node n;
      n.c = Interval(constant);
      n.v = constant;
      return add(std::move(n));
    }
    if (call_syntax) return call(id, start);
    if (is_function(id))
      throw ParseError{std::string("'")
                           .append(id)
                           .append("' at position ")
                           .append(position(start))
                           .append(" is a function: write ")
                           .append(id)
                           .append("(...)")};
    throw ParseError{std::string("unknown name '").append(id).append("' at position ").append(position(start))};
  }
  static bool is_function(const std::string& id) {
    for (const auto& f : kFunctions)
      if (id == f.name) return true;
    return id == "min" || id == "max" || id == "sum" || id == "avg" || id == "atan2";
  }
  int call(const std::string& id, std::size_t start) {
    Node n;
    n.op = Op::kFn;
    bool found = false;
    for (const auto& f : kFunctions) {
      if (id == f.name) n.fn = f.fn, found = true;
    }
    if (id == "min") n.op = Op::kMin, found = true;
    if (id == "max") n.op = Op::kMax, found = true;
    if (id == "sum") n.op = Op::kSum, found = true;
    if (id == "avg") n.op = Op::kAvg, found = true;
    if (id == "atan2") n.op = Op::kAtan2, found = true;
    if (!found)
      throw ParseError{std::string("unknown function '").append(id).append("' at position ").append(position(start))};
    if ((n.op == Op::kFn && !has_extension(n.fn)) || n.op == Op::kAtan2)
      no_extension(std::string("uses '").append(id).append("', which has no interval extension"));
    ++pos_;  // '('
    skip_space();
    if (peek() == ')')
      throw ParseError{
          std::string("'").append(id).append("' at position ").append(position(start)).append(" needs an argument")};
    n.args.push_back(ternary());
    skip_space();
    while (peek() == ',') {
      ++pos_;
      n.args.push_back(ternary());
      skip_space();
    }
    if (peek() != ')') {
      if (pos_ < s_.size()) unexpected();
      throw ParseError{std::string("the '(' of '")
                           .append(id)
                           .append("' at position ")
                           .append(position(start))
                           .append(" is never closed")};
    }
    ++pos_;
    const std::size_t want = n.op == Op::kFn ? 1 : n.op == Op::kAtan2 ? 2 : 0;
    if (want != 0 && n.args.size() != want)
      throw ParseError{std::string("'")
                           .append(id)
                           .append("' at position ")
                           .append(position(start))
                           .append(" takes ")
                           .append(want == 1 ? "one argument" : "two arguments")
                           .append(" (got ")
                           .append(std::to_string(n.args.size()))
                           .append(")")};
    return add(std::move(n));
  }

  int node(Op op, std::vector<int> args) {
    Node n;
    n.op = op;
    n.args = std::move(args);
    return add(std::move(n));
  }
  int add(Node n) {
    for (int a : n.args) n.depth = std::max(n.depth, nodes_[static_cast<std::size_t>(a)].depth + 1);
    nodes_.push_back(std::move(n));
    return static_cast<int>(nodes_.size()) - 1;
  }
  void no_extension(std::string note) {
    if (note_.empty()) note_ = std::move(note);
  }
  void enter() {
    if (++nesting_ > kMaxNesting)
      throw ParseError{std::string("nests deeper than ").append(std::to_string(kMaxNesting)).append(" levels")};
  }
  bool take(const char* op) {
    const std::size_t n = std::strlen(op);
    if (s_.compare(pos_, n, op) != 0) return false;
    pos_ += n;
    return true;
  }
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void skip_space() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  static std::string position(std::size_t p) { return std::to_string(p + 1); }
  [[noreturn]] static void not_a_function(const std::string& id, std::size_t start) {
    throw ParseError{
        std::string("'").append(id).append("' at position ").append(position(start)).append(" is not a function")};
  }
  /// The character at pos_ cannot continue the expression.
  [[noreturn]] void unexpected() const {
    const char c = s_[pos_];
    std::string why = std::string("unexpected '").append(1, c).append("' at position ").append(position(pos_));
    if (c == '=') why.append(" (a comparison is written ==)");
    if (c == ',') why.append(" (a ',' separates the arguments of a function)");
    if (c == '|' || c == '&') why.append(" (the logical operators are || and &&)");
    throw ParseError{std::move(why)};
  }

  const std::string& s_;
  const std::vector<std::string>& variables_;
  std::vector<Node>& nodes_;
  std::size_t pos_ = 0;
  int nesting_ = 0;
  std::string note_;
};

/// The program's instructions: the tree's operations, and the two-operand
/// ones with a constant or variable right operand folded in (x + 2 is `x; add
/// 2`, 3 - x `x; 3 minus`), so that most of a scenario's expressions run in
/// about one instruction per operator.
// clang-format off
enum class Code : std::uint8_t {
  kConst, kVar, kNeg, kFn, kSquare, kPowInt, kIf,
  kAdd, kSub, kMul, kDiv, kPow, kMin, kMax, kAtan2,
  kLess, kGreater, kLessEq, kGreaterEq, kEqual, kNotEqual, kAnd, kOr,
  // top + c, top - c, top * c, top / c, c - top, c / top:
  kAddC, kSubC, kMulC, kDivC, kFromC, kOverC,
  // the same with the variable x[index]:
  kAddV, kSubV, kMulV, kDivV
};
// clang-format on

/// One instruction of the postfix program over doubles.
struct Instr {
  Code code = Code::kConst;
  Fn fn = Fn::kSin;
  int index = 0;   // kVar and the *V forms: the variable
  double c = 0.0;  // kConst and the *C forms: the constant; kPowInt: the exponent
};

/// Applies `in` to the stack whose top is `top` (one past the last value);
/// returns the new top. Shared by the evaluation and the constant folding, so
/// that a folded constant is the value the program would compute.
[[gnu::always_inline]] inline double* execute(const Instr& in, double* top, const double* x) {
  const auto binary = [&](auto f) {
    top[-2] = f(top[-2], top[-1]);
    return top - 1;
  };
  const auto truth = [](bool b) { return b ? 1.0 : 0.0; };
  switch (in.code) {
    case Code::kConst:
      *top = in.c;
      return top + 1;
    case Code::kVar:
      *top = x[in.index];
      return top + 1;
    case Code::kNeg:
      top[-1] = -top[-1];
      return top;
    case Code::kFn:
      top[-1] = apply_double(in.fn, top[-1]);
      return top;
    case Code::kSquare:  // x^2 as x*x: correctly rounded, which libm's pow need not be
      top[-1] = top[-1] * top[-1];
      return top;
    case Code::kPowInt:
      top[-1] = std::pow(top[-1], in.c);
      return top;
    case Code::kIf:
      top[-3] = top[-3] != 0.0 ? top[-2] : top[-1];
      return top - 2;
    case Code::kAdd:
      return binary([](double a, double b) { return a + b; });
    case Code::kSub:
      return binary([](double a, double b) { return a - b; });
    case Code::kMul:
      return binary([](double a, double b) { return a * b; });
    case Code::kDiv:
      return binary([](double a, double b) { return a / b; });
    case Code::kPow:
      return binary([](double a, double b) { return std::pow(a, b); });
    case Code::kMin:  // NaN when either is (as the interval extension; std::min would pass a NaN in b)
      return binary([](double a, double b) { return std::isnan(a) || std::isnan(b) ? a + b : std::min(a, b); });
    case Code::kMax:
      return binary([](double a, double b) { return std::isnan(a) || std::isnan(b) ? a + b : std::max(a, b); });
    case Code::kAtan2:
      return binary([](double a, double b) { return std::atan2(a, b); });
    case Code::kLess:
      return binary([&](double a, double b) { return truth(a < b); });
    case Code::kGreater:
      return binary([&](double a, double b) { return truth(a > b); });
    case Code::kLessEq:
      return binary([&](double a, double b) { return truth(a <= b); });
    case Code::kGreaterEq:
      return binary([&](double a, double b) { return truth(a >= b); });
    case Code::kEqual:
      return binary([&](double a, double b) { return truth(a == b); });
    case Code::kNotEqual:
      return binary([&](double a, double b) { return truth(a != b); });
    case Code::kAnd:
      return binary([&](double a, double b) { return truth(a != 0.0 && b != 0.0); });
    case Code::kOr:
      return binary([&](double a, double b) { return truth(a != 0.0 || b != 0.0); });
    case Code::kAddC:
      top[-1] += in.c;
      return top;
    case Code::kSubC:
      top[-1] -= in.c;
      return top;
    case Code::kMulC:
      top[-1] *= in.c;
      return top;
    case Code::kDivC:
      top[-1] /= in.c;
      return top;
    case Code::kFromC:
      top[-1] = in.c - top[-1];
      return top;
    case Code::kOverC:
      top[-1] = in.c / top[-1];
      return top;
    case Code::kAddV:
      top[-1] += x[in.index];
      return top;
    case Code::kSubV:
      top[-1] -= x[in.index];
      return top;
    case Code::kMulV:
      top[-1] *= x[in.index];
      return top;
    case Code::kDivV:
      top[-1] /= x[in.index];
      return top;
  }
  return top;
}

/// The tree as a postfix program (an iterative walk: a sum of 5000 terms is a
/// tree 5000 deep). sum, avg, min and max of several arguments become chains of
/// two-operand steps in argument order, ((a + b) + c) / 3 for avg(a, b, c), as
/// muParser computed them. Steps whose operands are all constants are done
/// here, by execute(), so a folded value is the one the program would compute;
/// a + and * with a constant or variable on the left take it on the right
/// (both are exactly commutative in IEEE arithmetic).
class Compiler {
 public:
  explicit Compiler(const std::vector<Node>& nodes) : nodes_(nodes) {}

  std::vector<Instr> compile(int root, std::size_t& max_stack) {
    struct Frame {
      int node;
      std::size_t next = 0;          // the next argument to emit
      std::size_t stepped = 1;       // variadic: the arguments folded into the chain so far
      std::size_t second_start = 0;  // where the code of the second argument emitted starts
    };
    std::vector<Frame> walk{{root}};
    while (!walk.empty()) {
      Frame& f = walk.back();
      const Node& n = nodes_[static_cast<std::size_t>(f.node)];
      const bool variadic = n.op == Op::kSum || n.op == Op::kAvg || n.op == Op::kMin || n.op == Op::kMax;
      if (variadic && f.next > f.stepped) {  // argument f.next - 1 >= 1 is on the stack: fold it in
        step(n.op == Op::kMin ? Code::kMin : n.op == Op::kMax ? Code::kMax : Code::kAdd);
        f.stepped = f.next;
      }
      if (f.next < n.args.size()) {
        std::size_t k = f.next++;
        if (k == 1) f.second_start = code_.size();
        if (swapped(n)) k = 1 - k;    // the leaf on the left goes second
        walk.push_back({n.args[k]});  // f is invalid from here
        continue;
      }
      emit(n, f.second_start);
      walk.pop_back();
    }
    max_stack = max_;
    return std::move(code_);
  }

 private:
  bool is_leaf(int k) const {
    const Op op = nodes_[static_cast<std::size_t>(k)].op;
    return op == Op::kConst || op == Op::kVar;
  }
  /// a + X and a * X with a a leaf and X not: emitted as X + a, X * a.
  bool swapped(const Node& n) const {
    return (n.op == Op::kAdd || n.op == Op::kMul) && is_leaf(n.args[0]) && !is_leaf(n.args[1]);
  }
  // Emits n, its arguments being on the stack (a variadic node's already
  // folded to one; a two-operand node's second one from `second_start`).
  void emit(const Node& n, std::size_t second_start) {
    Instr in;
    switch (n.op) {
      case Op::kConst:
        in.c = n.v;
        return push(in, 0);
      case Op::kVar:
        in.code = Code::kVar;
        in.index = n.index;
        return push(in, 0);
      case Op::kFn:
        in.code = Code::kFn;
        in.fn = n.fn;
        return push(in, 1);
      case Op::kPowInt:
        in.code = n.index == 2 ? Code::kSquare : Code::kPowInt;
        in.c = n.index;
        return push(in, 1);
      case Op::kNeg:
        in.code = Code::kNeg;
        return push(in, 1);
      case Op::kIf:
        in.code = Code::kIf;
        return push(in, 3);
      case Op::kSum:
      case Op::kMin:
      case Op::kMax:
        return;  // the chain is complete
      case Op::kAvg: {
        Instr count;
        count.c = static_cast<double>(n.args.size());
        push(count, 0);
        return step(Code::kDiv);
      }
      default:
        return step(binary_code(n.op), second_start);
    }
  }
  /// The instruction of a two-operand node.
  static Code binary_code(Op op) {
    static constexpr std::pair<Op, Code> kBinary[] = {{Op::kAdd, Code::kAdd},       {Op::kSub, Code::kSub},
                                                      {Op::kMul, Code::kMul},       {Op::kDiv, Code::kDiv},
                                                      {Op::kPow, Code::kPow},       {Op::kAtan2, Code::kAtan2},
                                                      {Op::kLess, Code::kLess},     {Op::kGreater, Code::kGreater},
                                                      {Op::kLessEq, Code::kLessEq}, {Op::kGreaterEq, Code::kGreaterEq},
                                                      {Op::kEqual, Code::kEqual},   {Op::kNotEqual, Code::kNotEqual},
                                                      {Op::kAnd, Code::kAnd},       {Op::kOr, Code::kOr}};
    for (const auto& [o, c] : kBinary)
      if (o == op) return c;
    return Code::kAdd;  // not reached: every other Op is handled by emit()
  }
  /// A two-operand step, the right operand's code starting at `right_start`:
  /// folded when both operands are constants, else with a constant or
  /// variable right operand folded into the instruction, or for - and / a
  /// constant left one.
  void step(Code code, std::size_t right_start = 0) {
    Instr in;
    in.code = code;
    if (push_folded(in, 2)) return;
    const std::size_t n = code_.size();
    const Instr& right = code_[n - 1];
    const auto immediate = [&](Code c_form, Code v_form) {
      const bool constant = right.code == Code::kConst;
      if (!constant && right.code != Code::kVar) return false;
      Instr fused;
      fused.code = constant ? c_form : v_form;
      fused.c = right.c;
      fused.index = right.index;
      code_.back() = fused;
      --depth_;
      return true;
    };
    switch (code) {
      case Code::kAdd:
        if (immediate(Code::kAddC, Code::kAddV)) return;
        break;
      case Code::kSub:
        if (immediate(Code::kSubC, Code::kSubV)) return;
        break;
      case Code::kMul:
        if (immediate(Code::kMulC, Code::kMulV)) return;
        break;
      case Code::kDiv:
        if (immediate(Code::kDivC, Code::kDivV)) return;
        break;
      default:
        break;
    }
    // c - X and c / X, X's code starting at `right_start`: the constant
    // moves after it (X's code reads nothing below it), `X; c minus`. (A
    // subtree whose code ends in a constant is that constant alone.)
    if ((code == Code::kSub || code == Code::kDiv) && right_start >= 1 && code_[right_start - 1].code == Code::kConst) {
      Instr fused;
      fused.code = code == Code::kSub ? Code::kFromC : Code::kOverC;
      fused.c = code_[right_start - 1].c;
      code_.erase(code_.begin() + static_cast<std::ptrdiff_t>(right_start - 1));
      code_.push_back(fused);
      --depth_;
      return;
    }
    push(in, 2);
  }

  /// Pushes `in` (which takes `operands` values) folded to a constant when they all are; false when they are not.
  bool push_folded(const Instr& in, int operands) {
    const auto k = static_cast<std::size_t>(operands);
    const bool constant =
        operands > 0 && code_.size() >= k &&
        std::all_of(code_.end() - operands, code_.end(), [](const Instr& i) { return i.code == Code::kConst; });
    if (!constant) return false;
    double stack[3];
    double* top = stack;
    for (auto it = code_.end() - operands; it != code_.end(); ++it) top = execute(*it, top, nullptr);
    execute(in, top, nullptr);
    code_.resize(code_.size() - k);
    Instr folded;
    folded.c = stack[0];
    code_.push_back(folded);
    depth_ = depth_ + 1 - k;
    return true;
  }
  void push(const Instr& in, int operands) {
    if (push_folded(in, operands)) return;
    code_.push_back(in);
    depth_ = depth_ + 1 - static_cast<std::size_t>(operands);
    max_ = std::max(max_, depth_);
  }

  const std::vector<Node>& nodes_;
  std::vector<Instr> code_;
  std::size_t depth_ = 0, max_ = 0;
};

/// The point evaluation: the program and the size of stack it needs.
struct Program {
  static constexpr std::size_t kLocal = 64;  ///< values pending at once that fit the evaluation's own stack
  std::vector<Instr> code;
  std::size_t max_stack = 0;

  [[gnu::always_inline]] double run(double* stack, const double* x) const {
    double* top = stack;
    for (const Instr& in : code) top = execute(in, top, x);
    return stack[0];
  }
  /// A source with more than kLocal values pending at once: a stack grown once per thread.
  [[gnu::noinline, gnu::cold]] double run_large(const double* x) const {
    thread_local std::vector<double> big;
    if (big.size() < max_stack) big.resize(max_stack);
    return run(big.data(), x);
  }
  double eval(const double* x) const {
    if (max_stack > kLocal) [[unlikely]]
      return run_large(x);
    double stack[kLocal];
    return run(stack, x);
  }
};

/// The interval extension: the tree, evaluated recursively from the root.
struct Tree {
  std::vector<Node> nodes;
  int root = -1;  // -1: no interval extension (see note)
  std::string note;

  Interval eval(int k, const Interval* values) const {
    const Node& n = nodes[static_cast<std::size_t>(k)];
    const auto arg = [&](std::size_t i) { return eval(n.args[i], values); };
    switch (n.op) {
      case Op::kConst:
        return n.c;
      case Op::kVar:
        return values[n.index];
      case Op::kNeg:
        return -arg(0);
      case Op::kAdd:
        return arg(0) + arg(1);
      case Op::kSub:
        return arg(0) - arg(1);
      case Op::kMul:
        return arg(0) * arg(1);
      case Op::kDiv:
        return arg(0) / arg(1);
      case Op::kPowInt:
        return pow(arg(0), n.index);
      case Op::kPow:
        return interval_pow(arg(0), arg(1));
      case Op::kFn:
        return apply(n.fn, arg(0));
      case Op::kMin:
      case Op::kMax:
      case Op::kSum:
      case Op::kAvg: {
        Interval r = arg(0);
        for (std::size_t i = 1; i < n.args.size(); ++i) {
          const Interval b = arg(i);
          r = n.op == Op::kMin ? interval_min(r, b) : n.op == Op::kMax ? interval_max(r, b) : r + b;
        }
        return n.op == Op::kAvg ? r / static_cast<double>(n.args.size()) : r;
      }
      default:
        break;  // no interval extension: never in a tree with a root
    }
    return Interval::nan();
  }
};

std::string shortest(double v) {  // the shortest text that reads back as v
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

}  // namespace

struct Expression::Compiled {
  Program program;
  Tree tree;
};

Expression::Expression(std::string source, std::vector<std::string> variables, std::string where)
    : source_(std::move(source)), variables_(std::move(variables)), where_(std::move(where)) {
  auto compiled = std::make_shared<Compiled>();
  Tree& tree = compiled->tree;
  int root = -1;
  try {
    Parser parser(source_, variables_, tree.nodes);
    root = parser.parse();
    tree.note = parser.note();
  } catch (const ParseError& e) {
    std::string allowed;
    for (const auto& v : variables_) allowed += (allowed.empty() ? "" : ", ") + v;
    throw_usage(where_ + ": cannot parse expression '" + source_ + "': " + e.why + " (expected an expression in " +
                (allowed.empty() ? std::string("no variables") : allowed) +
                ", with functions such as sin, cos, exp, sqrt, abs)");
  }
  compiled->program.code = Compiler(tree.nodes).compile(root, compiled->program.max_stack);
  if (tree.note.empty() && tree.nodes[static_cast<std::size_t>(root)].depth > kMaxDepth)
    tree.note =
        std::string("nests deeper than the interval extension's ").append(std::to_string(kMaxDepth)).append(" levels");
  tree.root = tree.note.empty() ? root : -1;
  if (tree.root < 0) tree.nodes.clear();
  check_enclosure(*compiled);
  compiled_ = std::move(compiled);
}

// The safety net: the interval extension against the point evaluation at test
// points (each variable at 0.3, 1.7 or -0.9: every combination for up to 4
// variables, else 27 fixed pseudo-random ones). A finite value must lie in the
// point enclosure (up to 1e-12 relative); a non-finite one needs a non-finite
// enclosure. A disagreement (a bug, or a value at a pole that the two read
// differently) drops the extension.
void Expression::check_enclosure(Compiled& compiled) const {
  Tree& tree = compiled.tree;
  const std::size_t nv = variables_.size();
  const double trial[3] = {0.3, 1.7, -0.9};
  std::size_t combos = 1;
  for (std::size_t i = 0; i < nv && combos <= 81; ++i) combos *= 3;
  const bool all = combos <= 81;
  if (!all) combos = 27;
  std::vector<Interval> box(nv);
  std::vector<double> x(nv);
  std::uint64_t state = 0x9E3779B97F4A7C15ULL;
  for (std::size_t k = 0; tree.root >= 0 && k < combos; ++k) {
    std::size_t code = k;
    for (std::size_t i = 0; i < nv; ++i) {
      std::size_t pick = 0;
      if (all) {
        pick = code % 3, code /= 3;
      } else {
        state = state * 6364136223846793005ULL + 1442695040888963407ULL;
        pick = k < 3 ? k : static_cast<std::size_t>((state >> 33) % 3);
      }
      x[i] = trial[pick];
      box[i] = Interval(trial[pick]);
    }
    const double value = compiled.program.eval(x.data());
    const Interval r = tree.eval(tree.root, box.data());
    bool agrees;
    if (std::isfinite(value)) {
      const double tol = 1e-12 * std::abs(value) + 1e-300;
      agrees = r.is_finite() && r.lo - tol <= value && value <= r.hi + tol;
    } else {
      agrees = !r.is_finite();
    }
    if (!agrees) {
      std::string os("the interval extension disagrees with the value at ");
      for (std::size_t i = 0; i < nv; ++i)
        os.append(i ? ", " : "").append(variables_[i]).append(" = ").append(shortest(x[i]));
      os.append(" (value: ")
          .append(shortest(value))
          .append(", interval: [")
          .append(shortest(r.lo))
          .append(", ")
          .append(shortest(r.hi))
          .append("])");
      tree.note = std::move(os);
      tree.nodes.clear();
      tree.root = -1;
    }
  }
}

Expression::Expression(const Expression&) = default;
Expression& Expression::operator=(const Expression&) = default;
Expression::Expression(Expression&&) noexcept = default;
Expression& Expression::operator=(Expression&&) noexcept = default;
Expression::~Expression() = default;

double Expression::eval(const double* values) const { return compiled_->program.eval(values); }  // inlined

bool Expression::has_enclosure() const { return compiled_ && compiled_->tree.root >= 0; }

const std::string& Expression::enclosure_note() const {
  static const std::string kNone;
  return compiled_ ? compiled_->tree.note : kNone;
}

bool Expression::enclose(const Interval* values, Interval* out) const {
  if (!has_enclosure()) return false;
  *out = compiled_->tree.eval(compiled_->tree.root, values);
  return true;
}

}  // namespace contrail
