#pragma once
/// @file
/// A reference trajectory given by user expressions in t (scenario files:
/// `reference.kind: expression`). Application layer: the core's Reference
/// interface (references/reference.hpp) given by expressions (expr/expression.hpp).

#include <memory>
#include <string>
#include <vector>

#include "contrail/expr/expression.hpp"
#include "contrail/references/reference.hpp"

namespace contrail {

/// User expressions in t for each component of qr, qrd and qrdd. Thread-safe (copies share the expressions).
class ExpressionReference final : public Reference {
 public:
  ExpressionReference(std::vector<Expression> qr, std::vector<Expression> qrd, std::vector<Expression> qrdd);
  int dof() const override { return static_cast<int>(qr_.size()); }
  void eval(double t, VecRef qr, VecRef qrd, VecRef qrdd) const override;
  /// By the expressions' interval extensions (Expression::enclose); false when
  /// one of them has none (Expression::has_enclosure()).
  bool enclose(Interval t, IVec& qr, IVec& qrd, IVec& qrdd) const override;
  std::unique_ptr<Reference> clone() const override { return std::make_unique<ExpressionReference>(*this); }
  std::string kind() const override { return "expression"; }

 private:
  std::vector<Expression> qr_, qrd_, qrdd_;
};

}  // namespace contrail
