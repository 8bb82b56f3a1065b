#include "contrail/expr/expression.hpp"

#include <muParser.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <numbers>

#include "contrail/core/error.hpp"

namespace contrail {

struct Expression::Impl {
  mu::Parser parser;
  std::vector<double> values;
};

Expression::Expression(std::string source, std::vector<std::string> variables, std::string where)
    : source_(std::move(source)), variables_(std::move(variables)), where_(std::move(where)) {
  compile();
  build_enclosure();
}

void Expression::compile() {
  impl_ = std::make_unique<Impl>();
  impl_->values.assign(variables_.size(), 0.0);
  try {
    impl_->parser.DefineConst("pi", std::numbers::pi);
    impl_->parser.DefineConst("e", std::numbers::e);
    for (std::size_t i = 0; i < variables_.size(); ++i) impl_->parser.DefineVar(variables_[i], &impl_->values[i]);
    impl_->parser.SetExpr(source_);
    (void)impl_->parser.Eval();  // forces the parse: syntax errors and unknown names surface here
  } catch (const mu::Parser::exception_type& ex) {
    std::string allowed;
    for (const auto& v : variables_) allowed += (allowed.empty() ? "" : ", ") + v;
    throw_usage(where_ + ": cannot parse expression '" + source_ + "': " + ex.GetMsg() +
                " (expected an expression in " + (allowed.empty() ? std::string("no variables") : allowed) +
                ", with functions such as sin, cos, exp, sqrt, abs)");
  }
}

Expression::Expression(const Expression& other)
    : source_(other.source_), variables_(other.variables_), where_(other.where_), enclosure_(other.enclosure_) {
  compile();
}

Expression& Expression::operator=(const Expression& other) {
  if (this != &other) {
    source_ = other.source_;
    variables_ = other.variables_;
    where_ = other.where_;
    compile();
    enclosure_ = other.enclosure_;
  }
  return *this;
}

Expression::Expression(Expression&&) noexcept = default;
Expression& Expression::operator=(Expression&&) noexcept = default;
Expression::~Expression() = default;

double Expression::eval(const double* values) const {
  for (std::size_t i = 0; i < impl_->values.size(); ++i) impl_->values[i] = values[i];
  try {
    return impl_->parser.Eval();
  } catch (const mu::Parser::exception_type&) {
    return std::numeric_limits<double>::quiet_NaN();
  }
}

// ---------------------------------------------------------------------------
// The interval extension: a recursive-descent parser of the source into an
// immutable tree of interval operations. Its grammar follows muParser 2.3.3's
// precedence (muParserDef.h: prADD_SUB 5 < prMUL_DIV 6 = prINFIX 6 < prPOW 7,
// ^ right-associative), lowest first:
//
//   sum     := product (('+' | '-') product)*
//   product := signed (('*' | '/') signed)*
//   signed  := ('-' | '+') signed | power       a sign binds looser than ^: -2^2 = -4
//   power   := primary ('^' signed)?             right-associative, the exponent may
//                                                carry a sign: 2^-2^2 = 2^(-(2^2))
//   primary := number | name | name '(' sum (',' sum)* ')' | '(' sum ')'
//
// (A sign has muParser's priority of * and /, but -(a*b) = (-a)*b exactly, so
// binding it to the factor alone gives the same values.)

namespace {

enum class Op { kConst, kVar, kNeg, kAdd, kSub, kMul, kDiv, kPowInt, kPow, kFn, kMin, kMax, kSum, kAvg };
enum class Fn { kSin, kCos, kTan, kExp, kLog, kLog2, kLog10, kSqrt, kAbs, kTanh, kSinh, kCosh, kAtan, kAsin, kAcos };

struct Node {
  Op op = Op::kConst;
  Interval c;        // kConst
  int index = 0;     // kVar: the variable; kPowInt: the exponent
  Fn fn = Fn::kSin;  // kFn
  std::vector<int> args;
  int depth = 1;  // of the subtree (the evaluation recurses this deep)
};

/// The deepest nesting the parser (recursive) and the tree's evaluation
/// (recursive) accept: deeper sources (t+t+...+t with 500 terms, 500
/// parentheses) get no interval extension rather than risk the stack.
constexpr int kMaxDepth = 500;

struct FnName {
  const char* name;
  Fn fn;
};
constexpr FnName kFunctions[] = {{"sin", Fn::kSin},   {"cos", Fn::kCos},   {"tan", Fn::kTan},   {"exp", Fn::kExp},
                                 {"log", Fn::kLog},   {"ln", Fn::kLog},    {"log2", Fn::kLog2}, {"log10", Fn::kLog10},
                                 {"sqrt", Fn::kSqrt}, {"abs", Fn::kAbs},   {"tanh", Fn::kTanh}, {"sinh", Fn::kSinh},
                                 {"cosh", Fn::kCosh}, {"atan", Fn::kAtan}, {"asin", Fn::kAsin}, {"acos", Fn::kAcos}};

/// Thrown by the parser: the construct it cannot extend to intervals, as the note.
struct NoExtension {
  std::string note;
};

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

class IntervalParser {
 public:
  IntervalParser(const std::string& source, const std::vector<std::string>& variables, const mu::valmap_type& constants,
                 std::vector<Node>& nodes)
      : s_(source), variables_(variables), constants_(constants), nodes_(nodes) {}

  int parse() {
    const int root = sum();
    skip_space();
    if (pos_ < s_.size()) unexpected();
    return root;
  }

 private:
  int sum() {
    int lhs = product();
    for (;;) {
      skip_space();
      if (peek() != '+' && peek() != '-') return lhs;
      const Op op = s_[pos_++] == '+' ? Op::kAdd : Op::kSub;
      lhs = binary(op, lhs, product());
    }
  }
  int product() {
    int lhs = signed_factor();
    for (;;) {
      skip_space();
      if (peek() != '*' && peek() != '/') return lhs;
      const Op op = s_[pos_++] == '*' ? Op::kMul : Op::kDiv;
      lhs = binary(op, lhs, signed_factor());
    }
  }
  int signed_factor() {  // every recursion of the parser passes here
    if (++nesting_ > kMaxDepth) too_deep();
    const int r = signed_factor_body();
    --nesting_;
    return r;
  }
  int signed_factor_body() {
    skip_space();
    if (peek() == '+') {
      ++pos_;
      return signed_factor();
    }
    if (peek() == '-') {
      ++pos_;
      const int a = signed_factor();
      if (nodes_[static_cast<std::size_t>(a)].op == Op::kConst) {  // a negative literal: exact
        Node n;
        n.c = -nodes_[static_cast<std::size_t>(a)].c;
        return add(std::move(n));
      }
      Node n;
      n.op = Op::kNeg;
      n.args = {a};
      return add(std::move(n));
    }
    return power();
  }
  int power() {
    const int base = primary();
    skip_space();
    if (peek() != '^') return base;
    ++pos_;
    const int exponent = signed_factor();  // right-associative: 2^3^2 = 2^9
    const Node& ex = nodes_[static_cast<std::size_t>(exponent)];
    Node n;
    if (ex.op == Op::kConst && ex.c.lo == ex.c.hi && ex.c.lo == std::floor(ex.c.lo) && std::abs(ex.c.lo) <= 0x1p30) {
      n.op = Op::kPowInt;  // an integer literal: pow(Interval, int)
      n.index = static_cast<int>(ex.c.lo);
      n.args = {base};
    } else {
      n.op = Op::kPow;
      n.args = {base, exponent};
    }
    return add(std::move(n));
  }
  int primary() {
    skip_space();
    const char c = peek();
    if (c == '(') {
      ++pos_;
      const int inner = sum();
      expect(')');
      return inner;
    }
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') return number();
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') return name();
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
    if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v))
      throw NoExtension{std::string("the interval parser cannot read the number '").append(text).append("'")};
    Node n;
    n.c = literal(text, v);
    return add(std::move(n));
  }
  int name() {
    const std::size_t start = pos_;
    while (pos_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_')) ++pos_;
    const std::string id = s_.substr(start, pos_ - start);
    if (peek() == '(') return call(id);
    for (std::size_t i = 0; i < variables_.size(); ++i) {
      if (variables_[i] == id) {
        Node n;
        n.op = Op::kVar;
        n.index = static_cast<int>(i);
        return add(std::move(n));
      }
    }
    if (const auto it = constants_.find(id); it != constants_.end()) {
      Node n;
      n.c = Interval(it->second);  // the double muParser uses
      return add(std::move(n));
    }
    throw NoExtension{std::string("the interval parser does not know the name '").append(id).append("'")};
  }
  int call(const std::string& id) {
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
    if (!found) throw NoExtension{std::string("uses '").append(id).append("', which has no interval extension")};
    ++pos_;  // '('
    n.args.push_back(sum());
    skip_space();
    while (peek() == ',') {
      ++pos_;
      n.args.push_back(sum());
      skip_space();
    }
    expect(')');
    if (n.op == Op::kFn && n.args.size() != 1)
      throw NoExtension{std::string("the interval parser expects one argument of '").append(id).append("'")};
    return add(std::move(n));
  }

  int binary(Op op, int a, int b) {
    Node n;
    n.op = op;
    n.args = {a, b};
    return add(std::move(n));
  }
  int add(Node n) {
    for (int a : n.args) n.depth = std::max(n.depth, nodes_[static_cast<std::size_t>(a)].depth + 1);
    if (n.depth > kMaxDepth) too_deep();
    nodes_.push_back(std::move(n));
    return static_cast<int>(nodes_.size()) - 1;
  }
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void skip_space() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  void expect(char c) {
    skip_space();
    if (peek() != c) unexpected();
    ++pos_;
  }
  [[noreturn]] static void too_deep() {
    throw NoExtension{
        std::string("nests deeper than the interval parser's ").append(std::to_string(kMaxDepth)).append(" levels")};
  }
  /// The construct at pos_: an operator without an interval extension
  /// (comparisons, logic, ?:, a top-level ',') or something unreadable.
  [[noreturn]] void unexpected() const {
    static const char* const kOperators[] = {"<=", ">=", "==", "!=", "&&", "||", "<", ">", "=", "?", ":", ",", "!"};
    for (const char* op : kOperators) {
      if (s_.compare(pos_, std::strlen(op), op) == 0)
        throw NoExtension{std::string("uses '").append(op).append("', which has no interval extension")};
    }
    if (pos_ >= s_.size()) throw NoExtension{"the interval parser reached the end of the expression unexpectedly"};
    throw NoExtension{std::string("the interval parser cannot read '")
                          .append(s_.substr(pos_))
                          .append("' (position ")
                          .append(std::to_string(pos_ + 1))
                          .append(")")};
  }

  const std::string& s_;
  const std::vector<std::string>& variables_;
  const mu::valmap_type& constants_;
  std::vector<Node>& nodes_;
  std::size_t pos_ = 0;
  int nesting_ = 0;
};

}  // namespace

struct Expression::Enclosure {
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
    }
    return Interval::nan();
  }
};

void Expression::build_enclosure() {
  auto enc = std::make_shared<Enclosure>();
  try {
    enc->root = IntervalParser(source_, variables_, impl_->parser.GetConst(), enc->nodes).parse();
  } catch (const NoExtension& e) {
    enc->note = e.note;
    enc->nodes.clear();
    enc->root = -1;
  }
  // The safety net: the tree against muParser at test points (each variable
  // at 0.3, 1.7 or -0.9: every combination for up to 4 variables, else 27
  // fixed pseudo-random ones). A finite muParser value must lie in the
  // point enclosure (up to 1e-12 relative); a non-finite one needs a non-finite enclosure.
  const std::size_t nv = variables_.size();
  const double trial[3] = {0.3, 1.7, -0.9};
  std::size_t combos = 1;
  for (std::size_t i = 0; i < nv && combos <= 81; ++i) combos *= 3;
  const bool all = combos <= 81;
  if (!all) combos = 27;
  std::vector<Interval> box(nv);
  std::uint64_t state = 0x9E3779B97F4A7C15ULL;
  for (std::size_t k = 0; enc->root >= 0 && k < combos; ++k) {
    std::size_t code = k;
    for (std::size_t i = 0; i < nv; ++i) {
      std::size_t pick = 0;
      if (all) {
        pick = code % 3, code /= 3;
      } else {
        state = state * 6364136223846793005ULL + 1442695040888963407ULL;
        pick = k < 3 ? k : static_cast<std::size_t>((state >> 33) % 3);
      }
      impl_->values[i] = trial[pick];
      box[i] = Interval(trial[pick]);
    }
    double mu_value = std::numeric_limits<double>::quiet_NaN();
    try {
      mu_value = impl_->parser.Eval();
    } catch (const mu::Parser::exception_type&) {
    }
    const Interval r = enc->eval(enc->root, box.data());
    bool agrees;
    if (std::isfinite(mu_value)) {
      const double tol = 1e-12 * std::abs(mu_value) + 1e-300;
      agrees = r.is_finite() && r.lo - tol <= mu_value && mu_value <= r.hi + tol;
    } else {
      agrees = !r.is_finite();
    }
    if (!agrees) {
      const auto shortest = [](double v) {  // the shortest text that reads back as v
        char buf[32];
        const auto res = std::to_chars(buf, buf + sizeof buf, v);
        return std::string(buf, res.ptr);
      };
      std::string os("interval parse disagrees with muParser at ");
      for (std::size_t i = 0; i < nv; ++i)
        os.append(i ? ", " : "").append(variables_[i]).append(" = ").append(shortest(box[i].lo));
      os.append(" (muParser: ")
          .append(shortest(mu_value))
          .append(", interval: [")
          .append(shortest(r.lo))
          .append(", ")
          .append(shortest(r.hi))
          .append("])");
      enc->note = std::move(os);
      enc->nodes.clear();
      enc->root = -1;
    }
  }
  enclosure_ = std::move(enc);
}

bool Expression::has_enclosure() const { return enclosure_ && enclosure_->root >= 0; }

const std::string& Expression::enclosure_note() const {
  static const std::string kNone;
  return enclosure_ ? enclosure_->note : kNone;
}

bool Expression::enclose(const Interval* values, Interval* out) const {
  if (!has_enclosure()) return false;
  *out = enclosure_->eval(enclosure_->root, values);
  return true;
}

}  // namespace contrail
