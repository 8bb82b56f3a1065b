#include "contrail/expr/expression.hpp"

#include <muParser.h>

#include <cmath>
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
    : source_(other.source_), variables_(other.variables_), where_(other.where_) {
  compile();
}

Expression& Expression::operator=(const Expression& other) {
  if (this != &other) {
    source_ = other.source_;
    variables_ = other.variables_;
    where_ = other.where_;
    compile();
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

}  // namespace contrail
