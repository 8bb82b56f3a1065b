#pragma once
/// @file
/// Contraction-based robust (CBR) controllers of the paper: the direct
/// incremental feedback of Theorem 1 (16), the dual one of Theorem 2 (21),
/// both integrated along the straight-line geodesic (24), and the linear
/// special case of Theorem 3 (25). See docs/method.md §5-§7.

#include <Eigen/Cholesky>

#include "contrail/controllers/controller.hpp"
#include "contrail/models/plant.hpp"

namespace contrail {

// GeodesicRule, the quadrature rule of the geodesic integral (24), is declared in models/model.hpp.
GeodesicRule parse_geodesic_rule(const std::string& name);  ///< "euler" | "midpoint" | "rk4"
std::string to_string(GeodesicRule rule);

/// Settings of the geodesic integration (24).
/// The largest N_g accepted: a control step costs about N_g x 45 ns on model A,
/// so 10^6 nodes are 45 ms per control step (beyond any real-time use).
inline constexpr int kMaxGeodesicSteps = 1'000'000;

struct GeodesicOptions {
  int steps = 10;  ///< N_g in [1, kMaxGeodesicSteps], the paper's number of iterations (Remark 6)
  GeodesicRule rule = GeodesicRule::kEuler;
};

/// Common machinery of the integrated CBR controllers.
///
/// Both (16) and (21) have the form K(x, u) x = (1 + eps) R^-1 N(q) (-df2/dx x - v)
/// with a vector v that depends on the gains and x only (not on the node of
/// the geodesic). Since df2/dx x = -N^-1 (dN[e] a + dh[e, ed]) with a = FD(q, qd, u),
/// one forward-mode pass of the model along x gives everything:
///
///     K x = (1 + eps) R^-1 (dN[e] a + dh[e, ed] - N v).
///
/// The straight line from the target (x* = 0, u* = ID(qr, qrd, qrdd)) to x is
/// integrated with GeodesicOptions, the node at s evaluating the model at
/// q = qr + s e, qd = qrd + s ed with the input accumulated so far.
class IncrementalController : public Controller {
 public:
  /// Scratch of the geodesic integration over T (double: the control step;
  /// Dual: its derivative along one direction of x): n-vectors, of size N
  /// (Eigen::Dynamic: in the workspace, sized once; 1, 2, 3: fixed-size locals
  /// of the integration, kept in registers).
  template <class T, int N = Eigen::Dynamic>
  struct GeodesicScratch {
    explicit GeodesicScratch(int n) {
      for (auto* x : {&q, &qd, &Ru, &w, &u, &tmp, &k1, &k2, &k3, &k4}) x->resize(n);
    }
    Eigen::Matrix<T, N, 1> q, qd, Ru, w, u, tmp, k1, k2, k3, k4;
  };
  struct Workspace final : ControllerWorkspace {
    explicit Workspace(const Plant& plant);
    std::unique_ptr<ModelData> data;  ///< the nominal model's
    Vec e, ed, v, ustar, uj, h, tmp;
    Mat Nm;
    GeodesicScratch<double> geodesic;  // dof() > 3
    // input_jacobian: x, v and u as duals along one direction of x, the direction itself and v's derivative.
    GeodesicScratch<Dual> geodesic_dual;  // dof() > 3
    Eigen::Matrix<Dual, Eigen::Dynamic, 1> e_dual, ed_dual, v_dual, u_dual;
    Vec de, ded, dv;
  };

  IncrementalController(std::shared_ptr<const Plant> nominal, double eps, GeodesicOptions geodesic);
  int dof() const override { return plant_->dof(); }
  std::unique_ptr<ControllerWorkspace> make_workspace() const override;
  void compute(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& ws,
               VecRef u) const override;
  /// Exact du/dq, du/dqd of the integrated controller (the geodesic sum
  /// included): one nested forward-mode pass per direction of x. Falls back
  /// to central differences for a model without exact derivatives.
  bool input_jacobian(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& ws, VecRef u,
                      MatRef du_dq, MatRef du_dqd) const override;
  /// The enclosure of the integrated controller and its exact derivatives
  /// over a box: the same geodesic sum as compute() (the implemented
  /// quadrature, not the ideal integral (24)) over DualT<Interval>, one pass per
  /// direction of x. Needs the nominal model's interval extension.
  bool input_jacobian_interval(const IVec& qr, const IVec& qrd, const IVec& qrdd, const IVec& e, const IVec& ed,
                               IVec& u, IMat& du_de, IMat& du_ded) const override;

  const Plant& nominal() const { return *plant_; }
  double eps() const { return eps_; }
  const GeodesicOptions& geodesic() const { return geodesic_; }

  /// The incremental gain K(x, u) (n x 2n) at the point (q, qd) with input u,
  /// for the error direction x = [e; ed] (v depends on x for the dual law,
  /// through W^-1 x, but K itself does not). Allocates; for analysis and tests.
  virtual Mat gain(CVecRef q, CVecRef qd, CVecRef u) const = 0;
  bool incremental_gain(CVecRef q, CVecRef qd, CVecRef u, Mat& K) const override;

 protected:
  /// The traits shared by (16) and (21): eps, the geodesic, `condition`.
  ControllerTraits incremental_traits(PaperCondition condition) const;
  /// v(e, ed): the gain term, constant along the geodesic.
  virtual void gain_term(CVecRef e, CVecRef ed, VecRef v) const = 0;
  /// K = (1 + eps) R^-1 N [ -df2/de - Ge, -df2/ded - Ged ]: shared by gain().
  Mat gain_from_blocks(CVecRef q, CVecRef qd, CVecRef u, CMatRef Ge, CMatRef Ged) const;

 private:
  /// Integrates du/ds = (1 + eps) R^-1 (dN[e] a + dh - N v), a = FD(q_s, qd_s, u),
  /// from u* over s in [0, 1] with the geodesic rule. T = double (the control
  /// step), Dual (its derivative along one direction of x) or DualT<Interval>
  /// (its enclosure over a box, input_jacobian_interval(); then the reference
  /// and u*, of scalar Rs, are Interval too). n-arrays.
  /// The scratch is the workspace's (w.geodesic or w.geodesic_dual; a local
  /// one for intervals), the model's data w.data.
  template <class T, class Rs = double>
  void integrate(Workspace& w, const Rs* qr, const Rs* qrd, const T* e, const T* ed, const T* v, const Rs* ustar,
                 T* u) const;
  /// integrate() for N degrees of freedom known at compile time (1, 2, 3) or Eigen::Dynamic.
  template <class T, class Rs, int N>
  void integrate_n(Workspace& w, const Rs* qr, const Rs* qrd, const T* e, const T* ed, const T* v, const Rs* ustar,
                   T* u) const;
  /// The geodesic integral by the model itself (Model::incremental_geodesic,
  /// T = double, or incremental_geodesic_dual, T = Dual), u* included; false
  /// when the model does not provide it (then integrate() after target_input()).
  template <class T>
  bool model_geodesic(Workspace& w, const ReferenceSample& ref, const T* e, const T* ed, const T* v, T* u) const;
  /// w.ustar = ID(qr, qrd, qrdd).
  void target_input(const ReferenceSample& ref, Workspace& w) const;

  std::shared_ptr<const Plant> plant_;
  double eps_;
  GeodesicOptions geodesic_;
};

/// Theorem 1 (16): K = (1 + eps) R^-1 N [ -df2/de - J, -df2/ded - P ],
/// J, P symmetric positive definite n x n, eps >= 1. v = J e + P ed.
class CbrDirect final : public IncrementalController {
 public:
  CbrDirect(std::shared_ptr<const Plant> nominal, Mat J, Mat P, double eps, GeodesicOptions geodesic = {});
  std::string type() const override { return "cbr_direct"; }
  ControllerTraits traits() const override;
  Mat gain(CVecRef q, CVecRef qd, CVecRef u) const override;
  const Mat& J() const { return J_; }
  const Mat& P() const { return P_; }

 protected:
  void gain_term(CVecRef e, CVecRef ed, VecRef v) const override;

 private:
  Mat J_, P_;
};

/// Flat dual metric W = [[w11 I, w12 I], [w12 I, w22 I]] of Theorem 2.
struct DualMetric {
  double w11 = 1.0, w12 = -0.5, w22 = 1.0;
};

/// Theorem 2 (21), in the reading of docs/method.md §6 (why: §13):
///   K1 = Ne ( -w11 df2/de - w12 df2/ded - (2 w22 + beta w12) I )
///   K2 = Ne ( -T - w12 df2/de - w22 df2/ded - (beta w22 / 2) I ),  K = [K1 K2] W^-1,
/// Ne = (1 + eps) R^-1 N. Because W has scalar blocks, K x reduces to
/// Ne (-df2/dx x - v) with z = W^-1 x and v = (2 w22 + beta w12) z1 + (T + beta w22 / 2) z2.
class CbrDual final : public IncrementalController {
 public:
  CbrDual(std::shared_ptr<const Plant> nominal, DualMetric W, double beta, Mat T, double eps,
          GeodesicOptions geodesic = {});
  std::string type() const override { return "cbr_dual"; }
  ControllerTraits traits() const override;
  Mat gain(CVecRef q, CVecRef qd, CVecRef u) const override;
  const DualMetric& W() const { return W_; }
  double beta() const { return beta_; }
  const Mat& T() const { return T_; }
  /// W as a 2n x 2n matrix.
  Mat W_matrix() const;

 protected:
  void gain_term(CVecRef e, CVecRef ed, VecRef v) const override;

 private:
  DualMetric W_;
  double beta_;
  Mat T_;
};

/// Theorem 3 (25): K = (1 + eps) R^-1 N [ -J, -Ph - P ], constant when N is
/// constant, and u = u* + K x (no geodesic integration). For a plant whose N
/// varies, N is frozen at N(qr(t)): an approximation, named as such.
/// Ph is the bound on df2/ded of Theorem 3 (default 0).
class CbrLinear final : public Controller {
 public:
  struct Workspace final : ControllerWorkspace {
    explicit Workspace(const Plant& plant);
    std::unique_ptr<ModelData> data;  ///< the nominal model's
    Vec e, ed, ustar, h, tmp;
    Mat N;
  };
  CbrLinear(std::shared_ptr<const Plant> nominal, Mat J, Mat P, Mat Ph, double eps);
  std::string type() const override { return "cbr_linear"; }
  ControllerTraits traits() const override;
  /// K of (25) with N evaluated at q.
  bool incremental_gain(CVecRef q, CVecRef qd, CVecRef u, Mat& K) const override;
  int dof() const override { return plant_->dof(); }
  std::unique_ptr<ControllerWorkspace> make_workspace() const override;
  void compute(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& ws,
               VecRef u) const override;
  /// u = R^-1 (N(qr) (qrdd - (1 + eps)(J e + (P + Ph) ed)) + h(qr, qrd)) and its
  /// constant-in-x derivatives over a box (the nominal model's interval extension).
  bool input_jacobian_interval(const IVec& qr, const IVec& qrd, const IVec& qrdd, const IVec& e, const IVec& ed,
                               IVec& u, IMat& du_de, IMat& du_ded) const override;
  /// K at the reference configuration qr.
  Mat gain(CVecRef qr) const;
  double eps() const { return eps_; }

 private:
  std::shared_ptr<const Plant> plant_;
  Mat J_, P_, Ph_;
  double eps_;
};

/// Checks that A is an n x n symmetric positive definite matrix; throws a
/// usage Error "where: ... (expected a symmetric positive definite n x n matrix)".
void check_spd(CMatRef A, int n, const std::string& where);
/// Checks eps >= 1 (Assumption 2); throws a usage Error naming `where`.
void check_eps(double eps, const std::string& where);

}  // namespace contrail
