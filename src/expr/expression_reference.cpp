#include "contrail/expr/expression_reference.hpp"

#include "contrail/core/error.hpp"

namespace contrail {

ExpressionReference::ExpressionReference(std::vector<Expression> qr, std::vector<Expression> qrd,
                                         std::vector<Expression> qrdd)
    : qr_(std::move(qr)), qrd_(std::move(qrd)), qrdd_(std::move(qrdd)) {
  if (qrd_.size() != qr_.size() || qrdd_.size() != qr_.size())
    throw_usage("reference: q, dq and ddq must have the same number of components");
}

void ExpressionReference::eval(double t, VecRef qr, VecRef qrd, VecRef qrdd) const {
  for (std::size_t i = 0; i < qr_.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    qr[k] = qr_[i](t);
    qrd[k] = qrd_[i](t);
    qrdd[k] = qrdd_[i](t);
  }
}

bool ExpressionReference::enclose(Interval t, IVec& qr, IVec& qrd, IVec& qrdd) const {
  for (std::size_t i = 0; i < qr_.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    if (!qr_[i].enclose(t, &qr[k]) || !qrd_[i].enclose(t, &qrd[k]) || !qrdd_[i].enclose(t, &qrdd[k])) return false;
  }
  return true;
}

}  // namespace contrail
