#pragma once
/// @file
/// The model interface for fully-actuated mechanical systems
///
///     R u = N(q) qdd + C(q, qd) qd + G(q)                                 (4)
///
/// A Model is the immutable *structure* of a machine: its equations as a
/// function of a parameter vector `theta` (masses, lengths, gravity ...). The
/// same Model serves the nominal model (theta fixed, see Plant) and the true
/// plant (theta possibly time-varying, see TruePlant), and it is shared
/// read-only across threads. Every evaluation takes theta explicitly, and a
/// ModelData, the per-thread scratch made once by make_data() (the model/data
/// split of Pinocchio): no evaluation allocates, whatever the number of
/// degrees of freedom.

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <typeinfo>
#include <vector>

#include "contrail/core/dual.hpp"
#include "contrail/core/interval.hpp"
#include "contrail/core/types.hpp"

namespace contrail {

/// Description of one model parameter.
struct ParameterInfo {
  std::string name;         ///< key used in scenario files, e.g. "M"
  std::string unit;         ///< SI unit, e.g. "kg"
  bool positive = true;     ///< must be strictly positive (masses, lengths)
  std::string description;  ///< one line for help texts
  /// Must be >= 0 (a payload's mass); ignored when `positive`.
  bool nonnegative = false;
  /// The model's own value (a URDF's inertial values), NaN when it has none.
  /// A scenario's model.parameters may omit a parameter that has one.
  double nominal = std::numeric_limits<double>::quiet_NaN();
};

class Model;

/// Quadrature rule for the geodesic integral du/ds = K(s x, u(s)) x of the CBR
/// controllers (docs/method.md §5.1; the integral (24) of the paper). Declared
/// with the model because a model may integrate the geodesic itself
/// (Model::incremental_geodesic).
enum class GeodesicRule {
  kEuler,     ///< the paper's left-point sum (24): first order in 1/N_g
  kMidpoint,  ///< explicit midpoint: second order
  kRk4,       ///< classical Runge-Kutta: fourth order
};

/// One geodesic integral (24) of the CBR controllers (docs/method.md §5.1-§5.2):
///
///     du/ds = gain R^-1 w(s, u),  w = dN[e] a + dh[e, ed] - N v,  a = N^-1 (R u - h),
///
/// N, h at q = qr + s e, qd = qrd + s ed, from u(0) = u* = R^-1 (N(qr) qrdd + h(qr, qrd))
/// (= ID(qr, qrd, qrdd)) to u(1), with `steps` steps of `rule`. T = double (the
/// control step) or Dual (its derivative along one direction of x: e, ed and v
/// carry it). Arrays of length n (theta: p; R, R_inv: n x n column-major).
template <class T>
struct GeodesicIntegral {
  const double* theta = nullptr;
  const double *qr = nullptr, *qrd = nullptr, *qrdd = nullptr;  ///< the reference sample
  const T *e = nullptr, *ed = nullptr, *v = nullptr;            ///< x = [e; ed] and the gain term v
  const double* R = nullptr;                                    ///< nullptr: R = I
  const double* R_inv = nullptr;                                ///< nullptr: R = I
  double gain = 2.0;                                            ///< 1 + eps
  int steps = 10;                                               ///< N_g >= 1
  GeodesicRule rule = GeodesicRule::kEuler;
};

/// Per-thread scratch of one model's evaluations. A Model is immutable and
/// shared; each thread (each controller workspace, true-plant workspace,
/// closed loop, recorder) keeps the data that Model::make_data() returned and
/// passes it to every evaluation, which writes nothing else. A data belongs to
/// the model that made it (any model of the same type and size may share it:
/// it is scratch only); an evaluation given a data of another type or size
/// throws an internal Error (model_data_cast) instead of reading foreign storage.
///
/// The base class holds the scratch of Model's default implementations of
/// inertia_bias_jvp and incremental_kernel (central differences), sized for
/// `default_dof` degrees of freedom: what Model::make_data() returns. A model
/// with its own data derives from ModelData (LagrangianModel::Data) and passes
/// 0, or its number of degrees of freedom when it keeps those defaults.
class ModelData {
 public:
  explicit ModelData(int default_dof = 0);
  virtual ~ModelData();
  ModelData(const ModelData&) = delete;
  ModelData& operator=(const ModelData&) = delete;

 private:
  friend class Model;
  struct Defaults;  // src/models/model.cpp
  std::unique_ptr<Defaults> defaults_;
};

/// Throws the internal Error "model 'NAME': an evaluation was given a data
/// made by another model (...)". For model_data_cast and size checks.
[[noreturn]] void throw_foreign_model_data(const Model& model);

/// Abstract model of (4). Dimensions: q, qd in R^n, theta in R^p, N is n x n.
/// Every evaluation takes the caller's ModelData first (see ModelData).
class Model {
 public:
  virtual ~Model() = default;

  /// Registry name, e.g. "cart_pendulum".
  virtual std::string name() const = 0;
  /// Number of degrees of freedom n.
  virtual int dof() const = 0;
  /// The p parameters, in the order of theta.
  virtual const std::vector<ParameterInfo>& parameters() const = 0;
  /// Names of the n generalised coordinates (for help texts and plots).
  virtual std::vector<std::string> coordinate_names() const;
  /// Units of the n generalised coordinates ("m", "rad").
  virtual std::vector<std::string> coordinate_units() const;

  /// Index of parameter `name` in theta, or -1.
  int parameter_index(std::string_view name) const;
  /// Throws a usage Error naming the parameter if theta has the wrong size,
  /// a non-finite entry, or a non-positive entry where positivity is required.
  /// `where` prefixes the message (e.g. "model.parameters").
  void validate_parameters(CVecRef theta, const std::string& where) const;

  /// The scratch every evaluation takes, made once per thread (it allocates;
  /// the evaluations do not). The default is a ModelData sized for the
  /// default implementations below; a model overriding them returns its own.
  virtual std::unique_ptr<ModelData> make_data() const;

  /// Inertia N(q) (n x n, SPD) and bias h(q, qd) = C(q, qd) qd + G(q) (n).
  virtual void inertia_bias(ModelData& data, CVecRef theta, CVecRef q, CVecRef qd, MatRef N, VecRef h) const = 0;

  /// N, h and their directional derivatives along (dq, dqd):
  /// dN = sum_k dN/dq_k dq_k,  dh = dh/dq dq + dh/dqd dqd.
  /// The default implementation uses central finite differences (a fallback
  /// for models that cannot do better) with its scratch in the base part of
  /// `data`; LagrangianModel overrides it with exact forward-mode automatic
  /// differentiation.
  virtual void inertia_bias_jvp(ModelData& data, CVecRef theta, CVecRef q, CVecRef qd, CVecRef dq, CVecRef dqd,
                                MatRef N, VecRef h, MatRef dN, VecRef dh) const;
  /// N and h of a two-degree-of-freedom model over DualN<4>: q and qd carry
  /// their derivatives along four directions, N (2 x 2, column-major) and h
  /// come out with theirs, bit for bit those of four inertia_bias_jvp calls
  /// (one per direction). For the exact Jacobian of a controller in one pass
  /// (LbrController::input_jacobian). Returns false, leaving N and h alone,
  /// when the model does not provide it (the default; any other dof()).
  virtual bool inertia_bias_dual4(ModelData& data, CVecRef theta, const DualN<4>* q, const DualN<4>* qd, DualN<4>* N,
                                  DualN<4>* h) const;

  /// The CBR kernel at one geodesic node (docs/method.md §5.2): with
  /// a = N(q)^-1 (Ru - h(q, qd)), sets w = dN[dq] a + dh[dq, dqd] - N(q) v,
  /// i.e. -N (dFD/dx [dq; dqd] + v) at fixed u; (1 + eps) R^-1 w is K(x, u) x
  /// of (16) and (21), the integrand of the geodesic integral (24). Returns
  /// false when N(q) is not positive definite.
  /// Raw arrays of length n (theta: p) because this is the innermost call of
  /// every CBR control step; it does not allocate (the default uses
  /// inertia_bias_jvp and the base part of `data`; LagrangianModel fuses it
  /// into one forward-mode pass).
  virtual bool incremental_kernel(ModelData& data, const double* theta, const double* q, const double* qd,
                                  const double* dq, const double* dqd, const double* Ru, const double* v,
                                  double* w) const;

  /// incremental_kernel with every input carrying a derivative along one
  /// direction (nested forward mode): the derivative of the CBR controller
  /// itself, for the closed-loop Jacobian. Models that cannot provide it
  /// return false (has_dual_kernel() == false) and callers fall back to
  /// finite differences.
  virtual bool incremental_kernel_dual(ModelData& data, const double* theta, const Dual* q, const Dual* qd,
                                       const Dual* dq, const Dual* dqd, const Dual* Ru, const Dual* v, Dual* w) const;
  virtual bool has_dual_kernel() const { return false; }

  /// The whole geodesic integral `g` (see GeodesicIntegral) in one call, u
  /// (n) its end value u(1); NaN entries when N is not positive definite at a
  /// node. The same quadrature as the CBR controllers' loop over
  /// incremental_kernel, evaluated where the model's code is visible: u* comes
  /// out of the first node (at s = 0 with u = u*, a = qrdd exactly, so that
  /// node needs no solve and u* no evaluation of its own), and the sines and
  /// cosines of the coordinates come from one rotation recurrence along the
  /// straight line (LagrangianModel). Returns false when the model does not
  /// provide it (the default): the caller then runs its own loop.
  /// Allocation-free.
  virtual bool incremental_geodesic(ModelData& data, const GeodesicIntegral<double>& g, double* u) const;
  /// incremental_geodesic over Dual (the derivative of the control step along
  /// one direction of x, for the closed-loop Jacobian); false by default.
  virtual bool incremental_geodesic_dual(ModelData& data, const GeodesicIntegral<Dual>& g, Dual* u) const;
  /// incremental_geodesic over DualN<4>: the derivatives along all four
  /// directions of x of a two-degree-of-freedom model in one pass, bit for bit
  /// those of four incremental_geodesic_dual calls; false by default (and for
  /// another number of degrees of freedom).
  virtual bool incremental_geodesic_dual4(ModelData& data, const GeodesicIntegral<DualN<4>>& g, DualN<4>* u) const;

  /// Coriolis/centripetal matrix C(q, qd) with Ndot - 2C skew-symmetric.
  virtual void coriolis(ModelData& data, CVecRef theta, CVecRef q, CVecRef qd, MatRef C) const = 0;
  /// Gravity vector G(q) = dV/dq.
  virtual void gravity(ModelData& data, CVecRef theta, CVecRef q, VecRef G) const = 0;
  /// Potential energy V(q) with G = dV/dq (for energy checks).
  virtual double potential_energy(ModelData& data, CVecRef theta, CVecRef q) const = 0;

  /// True when inertia_bias_jvp is exact (analytic or automatic differentiation).
  virtual bool exact_derivatives() const { return false; }

  /// The interval extension of the model, for proofs over boxes (docs/method.md
  /// §10.8). N, C and G enclosed over every theta, q, qd of the box, each entry
  /// a DualT<Interval> whose derivative part encloses the derivative along the
  /// direction that q[i].d, qd[i].d carry (theta: exact per box, no direction).
  /// Arrays: theta p; q, qd, G n; N, C n x n column-major. It allocates (not a
  /// control-step path). Returns false when the model has no interval
  /// extension (has_interval_extension(); the default).
  virtual bool eval_interval(const Interval* theta, const DualT<Interval>* q, const DualT<Interval>* qd,
                             DualT<Interval>* N, DualT<Interval>* C, DualT<Interval>* G) const;
  /// incremental_kernel_dual over intervals: w enclosed over the box of its
  /// inputs (theta exact: the nominal model's). Returns false when N(q) is not
  /// certainly positive definite over the box, or without an interval extension.
  virtual bool incremental_kernel_interval(const double* theta, const DualT<Interval>* q, const DualT<Interval>* qd,
                                           const DualT<Interval>* dq, const DualT<Interval>* dqd,
                                           const DualT<Interval>* Ru, const DualT<Interval>* v,
                                           DualT<Interval>* w) const;
  virtual bool has_interval_extension() const { return false; }

 private:
  /// The base part of `data`, checked: sized for this model's dof() (else the
  /// internal Error of throw_foreign_model_data).
  ModelData::Defaults& defaults(ModelData& data) const;
};

/// `data` as the model's own data type D, for a model whose make_data()
/// returns a D: one type comparison, like workspace_cast for controllers
/// (controllers/controller.hpp). A data of another type throws the internal
/// Error of throw_foreign_model_data instead of reaching an unchecked cast.
template <class D>
D& model_data_cast(ModelData& data, const Model& model) {
  if (typeid(data) != typeid(D)) [[unlikely]]
    throw_foreign_model_data(model);
  return static_cast<D&>(data);
}

/// One entry of the model registry: what `model.type: NAME` in a scenario builds.
struct ModelType {
  std::string name;         ///< registry name, equal to the models' Model::name()
  std::string description;  ///< one line, for help texts and messages
  /// True when the scenario gives the number of degrees of freedom (`model.dof`).
  bool takes_dof = false;
  /// Builds the model; `dof` is the scenario's model.dof (0 when !takes_dof).
  std::function<std::shared_ptr<const Model>(int dof)> make;
  /// The scenario keys of model.* it reads besides type, dof, parameters and R
  /// (`urdf`: file, gravity, payload), for help texts.
  std::vector<std::string> keys = {};
};

/// Adds (or replaces) a model type. Thread-safe; call it before loading
/// scenarios. The built-in types (cart_pendulum, two_link_arm, linear, urdf)
/// are registered in src/models/model.cpp, one line each. `urdf` is read
/// from its file by the scenario reader (io/urdf.hpp: load_urdf_model); its
/// make() throws a usage Error saying so.
void register_model_type(ModelType type);
/// The registered model types, in registration order (built-ins first).
std::vector<ModelType> registered_model_types();
/// Copies the registered model type `name` into *out; false when there is none.
bool find_model_type(const std::string& name, ModelType* out);

/// Creates a model by registry name ("linear" with `dof` degrees of freedom).
/// Throws a usage Error listing the registered names for an unknown name.
std::shared_ptr<const Model> make_model(const std::string& name, int dof = 0);
/// Names of the registered models, in registration order.
std::vector<std::string> builtin_model_names();

}  // namespace contrail
