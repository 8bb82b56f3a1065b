#pragma once
/// @file
/// Scalar expressions in named variables (e.g. "9.8 + sin(t)"), evaluated by
/// muParser. Each Expression owns its own compiled parser: evaluation is cheap
/// (bytecode) but not thread-safe, so objects that hold expressions (TruePlant,
/// ExpressionReference, disturbances) are copied per thread; a copy re-compiles.

#include <memory>
#include <string>
#include <vector>

namespace contrail {

class Expression {
 public:
  /// Compiles `source` with the given variable names (plus the constants `pi`
  /// and `e`). Throws a usage Error "where: cannot parse expression '...': <why>"
  /// for syntax errors and unknown names.
  Expression(std::string source, std::vector<std::string> variables, std::string where);
  Expression(const Expression& other);
  Expression& operator=(const Expression& other);
  Expression(Expression&&) noexcept;
  Expression& operator=(Expression&&) noexcept;
  ~Expression();

  /// Value at `values` (one per variable, in constructor order).
  double eval(const double* values) const;
  /// Convenience for single-variable expressions.
  double operator()(double x) const { return eval(&x); }

  const std::string& source() const { return source_; }
  const std::vector<std::string>& variables() const { return variables_; }
  const std::string& where() const { return where_; }

 private:
  struct Impl;
  void compile();
  std::string source_;
  std::vector<std::string> variables_;
  std::string where_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace contrail
