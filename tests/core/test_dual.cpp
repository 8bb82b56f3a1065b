// Forward-mode dual numbers (core/dual.hpp): every function's derivative
// against a central difference, the arithmetic rules, and nesting (the second
// derivative that the CBR controllers' exact input Jacobian relies on).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "contrail/core/dual.hpp"

namespace contrail {
namespace {

/// f'(x) by central differences with step h: error O(h^2 f''') + O(eps/h).
double central(const std::function<double(double)>& f, double x, double h = 1e-6) {
  return (f(x + h) - f(x - h)) / (2.0 * h);
}

struct Case {
  const char* name;
  std::function<Dual(Dual)> fd;
  std::function<double(double)> f;
  std::vector<double> at;
};

TEST(Dual, EveryFunctionMatchesCentralDifferences) {
  const std::vector<Case> cases = {
      {"sin", [](Dual x) { return sin(x); }, [](double x) { return std::sin(x); }, {-2.0, 0.0, 0.7, 3.0}},
      {"cos", [](Dual x) { return cos(x); }, [](double x) { return std::cos(x); }, {-2.0, 0.0, 0.7, 3.0}},
      {"exp", [](Dual x) { return exp(x); }, [](double x) { return std::exp(x); }, {-3.0, 0.0, 0.5, 2.0}},
      {"log", [](Dual x) { return log(x); }, [](double x) { return std::log(x); }, {0.1, 1.0, 2.5, 40.0}},
      {"sqrt", [](Dual x) { return sqrt(x); }, [](double x) { return std::sqrt(x); }, {0.05, 1.0, 2.0, 100.0}},
      {"tanh", [](Dual x) { return tanh(x); }, [](double x) { return std::tanh(x); }, {-2.0, 0.0, 0.3, 1.5}},
      {"abs", [](Dual x) { return abs(x); }, [](double x) { return std::abs(x); }, {-2.0, -0.1, 0.4, 3.0}},
      {"pow 2.5", [](Dual x) { return pow(x, 2.5); }, [](double x) { return std::pow(x, 2.5); }, {0.2, 1.0, 3.0}},
      {"pow -1", [](Dual x) { return pow(x, -1.0); }, [](double x) { return 1.0 / x; }, {-2.0, 0.5, 4.0}},
      {"quotient",
       [](Dual x) { return (x * x + 1.0) / (x - 3.0); },
       [](double x) { return (x * x + 1.0) / (x - 3.0); },
       {-1.0, 0.0, 2.0, 5.0}},
      {"compound",
       [](Dual x) { return exp(sin(x)) * sqrt(x * x + 2.0) - 2.0 / (1.0 + tanh(x) * tanh(x)); },
       [](double x) {
         return std::exp(std::sin(x)) * std::sqrt(x * x + 2.0) - 2.0 / (1.0 + std::tanh(x) * std::tanh(x));
       },
       {-1.3, 0.2, 2.2}},
  };
  for (const auto& c : cases) {
    for (double x : c.at) {
      const Dual y = c.fd(Dual(x, 1.0));
      EXPECT_DOUBLE_EQ(y.v, c.f(x)) << c.name << " at " << x;
      const double ref = central(c.f, x);
      EXPECT_NEAR(y.d, ref, 1e-7 * (1.0 + std::abs(ref))) << c.name << "' at " << x;
    }
  }
}

TEST(Dual, DirectionScalesTheDerivative) {
  // The derivative along direction d is f'(x) d: linear in d.
  const Dual a = sin(Dual(0.4, 1.0)), b = sin(Dual(0.4, -3.0));
  EXPECT_DOUBLE_EQ(b.d, -3.0 * a.d);
  EXPECT_EQ(sin(Dual(0.4)).d, 0.0);  // a constant has no derivative
}

TEST(Dual, CompoundAssignmentMatchesTheOperators) {
  Dual x(1.5, 0.25), y(-0.5, 2.0);
  Dual p = x, q = x;
  p *= y;
  q /= y;
  EXPECT_EQ(p, x * y);
  EXPECT_EQ(q, x / y);
  EXPECT_DOUBLE_EQ(p.d, 0.25 * -0.5 + 1.5 * 2.0);           // product rule
  EXPECT_DOUBLE_EQ(q.d, (0.25 * -0.5 - 1.5 * 2.0) / 0.25);  // quotient rule
}

TEST(Dual, NestedDualsGiveTheSecondDerivative) {
  // f(x) = x^3 sin x: f'' = 6x sin x + 6x^2 cos x - x^3 sin x.
  using DD = DualT<Dual>;
  const double x = 0.8;
  const DD X(Dual(x, 1.0), Dual(1.0, 0.0));
  const DD f = X * X * X * sin(X);
  const double f1 = 3 * x * x * std::sin(x) + x * x * x * std::cos(x);
  const double f2 = 6 * x * std::sin(x) + 6 * x * x * std::cos(x) - x * x * x * std::sin(x);
  EXPECT_NEAR(f.v.v, x * x * x * std::sin(x), 1e-15);
  EXPECT_NEAR(f.d.v, f1, 1e-14);
  EXPECT_NEAR(f.v.d, f1, 1e-14);
  EXPECT_NEAR(f.d.d, f2, 1e-13);
}

TEST(DualN, EachDirectionIsBitForBitTheDualOfThatDirection) {
  // A function with every operation and function DualN has, nested in
  // DualT (as the CBR kernel nests it), over DualN<3> and three Dual passes.
  const auto f = [](auto x, auto y) {
    using std::abs, std::cos, std::exp, std::log, std::pow, std::sin, std::sqrt, std::tanh;
    auto r = x * y - y / x + 2.0 * x - 0.5 / y + (3.0 - x) * (y + 1.0) - x / 4.0;
    r += sin(x) * cos(y) + exp(0.1 * x) * log(y * y + 1.0) + sqrt(x * x + 2.0) + tanh(y) + abs(-x) + pow(y * y, 1.5);
    r -= -x;
    r *= (1.0 + y);
    r /= (2.0 + x * x);
    return r;
  };
  const double x0 = 0.7, y0 = -1.3;
  const double dx[3] = {1.0, 0.0, 0.25}, dy[3] = {0.0, 1.0, -2.0};
  DualN<3> X(x0), Y(y0);
  for (int k = 0; k < 3; ++k) {
    X.d.c[k] = dx[k];
    Y.d.c[k] = dy[k];
  }
  const DualN<3> r = f(X, Y);
  for (int k = 0; k < 3; ++k) {
    const Dual rk = f(Dual(x0, dx[k]), Dual(y0, dy[k]));
    EXPECT_EQ(r.v, rk.v);
    EXPECT_EQ(r.d.c[k], rk.d) << "direction " << k;
  }
  // Nested: DualT<DualN<3>> against DualT<Dual>, the inner derivative along (1, 0).
  using DN = DualT<DualN<3>>;
  using DD = DualT<Dual>;
  const DN Xn(X, DualN<3>(1.0)), Yn(Y, DualN<3>(0.0));
  const DN rn = f(Xn, Yn);
  for (int k = 0; k < 3; ++k) {
    const DD rk = f(DD(Dual(x0, dx[k]), Dual(1.0)), DD(Dual(y0, dy[k]), Dual(0.0)));
    EXPECT_EQ(rn.v.v, rk.v.v);
    EXPECT_EQ(rn.d.v, rk.d.v);
    EXPECT_EQ(rn.v.d.c[k], rk.v.d) << "direction " << k;
    EXPECT_EQ(rn.d.d.c[k], rk.d.d) << "direction " << k << " (mixed second derivative)";
  }
  EXPECT_TRUE(DualN<3>(2.0) < DualN<3>(3.0));
  EXPECT_EQ(value(DualT<DualN<3>>(DualN<3>(4.5))), 4.5);
}

}  // namespace
}  // namespace contrail
