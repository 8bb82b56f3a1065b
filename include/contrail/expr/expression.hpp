#pragma once
/// @file
/// Scalar expressions in named variables (e.g. "9.8 + sin(t)"), read by
/// contrail's own parser (src/expr/expression.cpp; the grammar in
/// docs/scenario-format.md) into an immutable tree, shared by the copies. The
/// tree gives two evaluations, both thread-safe on one object:
///
/// - eval(): a flat postfix program over doubles (constants folded), which
///   does not allocate;
/// - enclose(): the interval extension, which encloses the range of the
///   expression over a box rigorously, for the proofs over boxes of (state,
///   parameters, time) (docs/method.md §10.8), when every construct in the
///   source has one.

#include <memory>
#include <string>
#include <vector>

#include "contrail/core/interval.hpp"

namespace contrail {

class Expression {
 public:
  /// Compiles `source` with the given variable names (plus the constants `pi`
  /// and `e`, also spelled `_pi` and `_e`). Throws a usage Error "where: cannot
  /// parse expression '...': <why>" for syntax errors, unknown names, a wrong
  /// number of arguments, numbers beyond the doubles and sources nesting
  /// deeper than 500 levels (the why names the position, 1-based).
  Expression(std::string source, std::vector<std::string> variables, std::string where);
  Expression(const Expression& other);
  Expression& operator=(const Expression& other);
  Expression(Expression&&) noexcept;
  Expression& operator=(Expression&&) noexcept;
  ~Expression();

  /// Value at `values` (one per variable, in constructor order). Outside the
  /// domain the value is what libm gives (NaN for sqrt(-1), inf for 1/0);
  /// min and max are NaN when an argument is.
  double eval(const double* values) const;
  /// Convenience for single-variable expressions.
  double operator()(double x) const { return eval(&x); }

  /// Range of the expression over the box values[i] (one interval per variable,
  /// in constructor order): true when the expression has an interval extension
  /// (has_enclosure()), *out then contains every value it takes on the box, in
  /// exact arithmetic (decimal literals read exactly, named constants at their
  /// double values) and as eval() computes it (outward rounding covers each
  /// rounded operation). Where the expression leaves its domain on part of
  /// the box, *out is unbounded or NaN (a division by an interval holding 0,
  /// log reaching 0) or covers the part inside the domain (sqrt, asin, acos, as
  /// core/interval.hpp's sqrt); a consumer that needs a finite range checks
  /// Interval::is_finite(). Thread-safe. False (and *out untouched) without
  /// an interval extension.
  bool enclose(const Interval* values, Interval* out) const;
  /// Convenience for single-variable expressions (false for more than one variable).
  bool enclose(Interval x, Interval* out) const { return variables_.size() <= 1 && enclose(&x, out); }
  /// Whether enclose() is available: the source uses only numbers, the
  /// variables, named constants, + - * / ^, unary signs, parentheses and the
  /// functions sin cos tan exp log ln log2 log10 sqrt abs tanh sinh cosh atan
  /// asin acos min max sum avg (not rint, sign, atan2, the inverse hyperbolic
  /// functions, comparisons, logic or ?:), its tree is at most 500 levels deep,
  /// and the extension holds eval()'s value at a few test points.
  bool has_enclosure() const;
  /// Why has_enclosure() is false (e.g. "uses 'rint', which has no interval
  /// extension"), else empty.
  const std::string& enclosure_note() const;

  const std::string& source() const { return source_; }
  const std::vector<std::string>& variables() const { return variables_; }
  const std::string& where() const { return where_; }

 private:
  struct Compiled;
  void check_enclosure(Compiled& compiled) const;
  std::string source_;
  std::vector<std::string> variables_;
  std::string where_;
  std::shared_ptr<const Compiled> compiled_;  // immutable: shared by the copies
};

}  // namespace contrail
