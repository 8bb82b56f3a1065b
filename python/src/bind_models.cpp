/// @file
/// contrail.Model, contrail.Controller and contrail.TruePlant: the nominal
/// model (4), a controller with its workspace, and the true plant (5) of a
/// scenario, callable from Python on single states or batches of them.

#include <Eigen/Cholesky>

#include "bindings.hpp"
#include "contrail/models/true_plant.hpp"

namespace contrail::python {

namespace {

using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Arrays of states: shape (n,) is one state, (B, n) a batch of B.
struct Batch {
  py::ssize_t count = 1;
  bool single = true;
};

Batch batch_of(const Array& a, int n, const char* name) {
  Batch b;
  if (a.ndim() == 1 && a.shape(0) == n) return b;
  if (a.ndim() == 2 && a.shape(1) == n) {
    b.count = a.shape(0);
    b.single = false;
    return b;
  }
  std::string shape = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
  shape += a.ndim() == 1 ? ",)" : ")";
  throw Error(ErrorKind::kUsage, std::string(name) + ": expected shape (" + std::to_string(n) + ",) or (B, " +
                                     std::to_string(n) + "), got " + shape);
}

Batch common_batch(std::initializer_list<std::pair<const Array*, const char*>> args, int n) {
  Batch b;
  bool first = true;
  for (const auto& [a, name] : args) {
    const Batch x = batch_of(*a, n, name);
    if (first) {
      b = x;
      first = false;
    } else if (x.single != b.single || x.count != b.count) {
      throw Error(ErrorKind::kUsage, std::string(name) + ": its batch size differs from the first argument's");
    }
  }
  return b;
}

// Shapes as explicit vectors: a braced one-element list would bind to a scalar
// parameter of another constructor (clang: -Wbraced-scalar-init).
using Shape = std::vector<py::ssize_t>;
Array vectors(const Batch& b, int n) {
  return b.single ? Array(Shape{static_cast<py::ssize_t>(n)}) : Array(Shape{b.count, static_cast<py::ssize_t>(n)});
}
Array matrices(const Batch& b, int rows, int cols) {
  return b.single ? Array(Shape{static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols)})
                  : Array(Shape{b.count, static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols)});
}
Array scalars(const Batch& b) { return b.single ? Array(Shape{}) : Array(Shape{b.count}); }

using VMap = Eigen::Map<const Vec>;
using OutVec = Eigen::Map<Vec>;
using OutMat = Eigen::Map<RowMat>;

/// Loops over the batch (the GIL released for large batches).
template <class F>
void for_each_state(const Batch& b, F&& f) {
  if (b.count >= 256) {
    py::gil_scoped_release release;
    for (py::ssize_t k = 0; k < b.count; ++k) f(k);
  } else {
    for (py::ssize_t k = 0; k < b.count; ++k) f(k);
  }
}

/// The nominal model of a scenario: its Model at the nominal parameters, with R.
class PyModel {
 public:
  explicit PyModel(ScenarioPtr s) : s_(std::move(s)), plant_(s_->nominal), model_(&plant_->model()) {}

  int dof() const { return model_->dof(); }
  const Plant& plant() const { return *plant_; }

  /// N(q) and h(q, qd) per state; either output may be skipped.
  void inertia_bias(const Array& q, const Array* qd, Array* N, Array* h, const Batch& b) const {
    const int n = dof();
    auto data = model_->make_data();
    Mat Nm(n, n);
    Vec hv(n);
    const Vec zero = Vec::Zero(n);
    const double* qp = q.data();
    const double* qdp = qd ? qd->data() : nullptr;
    double* Np = N ? N->mutable_data() : nullptr;
    double* hp = h ? h->mutable_data() : nullptr;
    for_each_state(b, [&](py::ssize_t k) {
      model_->inertia_bias(*data, plant_->theta(), VMap(qp + k * n, n),
                           qdp ? CVecRef(VMap(qdp + k * n, n)) : CVecRef(zero), Nm, hv);
      if (Np) OutMat(Np + k * n * n, n, n) = Nm;
      if (hp) OutVec(hp + k * n, n) = hv;
    });
  }

  Array N(const Array& q) const {
    const Batch b = batch_of(q, dof(), "q");
    Array out = matrices(b, dof(), dof());
    inertia_bias(q, nullptr, &out, nullptr, b);
    return out;
  }
  Array h(const Array& q, const Array& qd) const {
    const Batch b = common_batch({{&q, "q"}, {&qd, "qd"}}, dof());
    Array out = vectors(b, dof());
    inertia_bias(q, &qd, nullptr, &out, b);
    return out;
  }
  Array C(const Array& q, const Array& qd) const {
    const int n = dof();
    const Batch b = common_batch({{&q, "q"}, {&qd, "qd"}}, n);
    Array out = matrices(b, n, n);
    auto data = model_->make_data();
    Mat Cm(n, n);
    const double *qp = q.data(), *qdp = qd.data();
    double* op = out.mutable_data();
    for_each_state(b, [&](py::ssize_t k) {
      model_->coriolis(*data, plant_->theta(), VMap(qp + k * n, n), VMap(qdp + k * n, n), Cm);
      OutMat(op + k * n * n, n, n) = Cm;
    });
    return out;
  }
  Array G(const Array& q) const {
    const int n = dof();
    const Batch b = batch_of(q, n, "q");
    Array out = vectors(b, n);
    auto data = model_->make_data();
    Vec g(n);
    const double* qp = q.data();
    double* op = out.mutable_data();
    for_each_state(b, [&](py::ssize_t k) {
      model_->gravity(*data, plant_->theta(), VMap(qp + k * n, n), g);
      OutVec(op + k * n, n) = g;
    });
    return out;
  }
  Array forward_dynamics(const Array& q, const Array& qd, const Array& u) const {
    const int n = dof();
    const Batch b = common_batch({{&q, "q"}, {&qd, "qd"}, {&u, "u"}}, n);
    Array out = vectors(b, n);
    auto data = model_->make_data();
    Mat Nm(n, n);
    Vec hv(n), rhs(n);
    Eigen::LLT<Mat> llt(n);
    const double *qp = q.data(), *qdp = qd.data(), *up = u.data();
    double* op = out.mutable_data();
    bool singular = false;
    for_each_state(b, [&](py::ssize_t k) {
      model_->inertia_bias(*data, plant_->theta(), VMap(qp + k * n, n), VMap(qdp + k * n, n), Nm, hv);
      rhs.noalias() = plant_->R() * VMap(up + k * n, n);
      rhs -= hv;
      llt.compute(Nm);
      if (llt.info() != Eigen::Success) {
        singular = true;
        OutVec(op + k * n, n).setConstant(std::numeric_limits<double>::quiet_NaN());
        return;
      }
      OutVec(op + k * n, n) = llt.solve(rhs);
    });
    if (singular) throw Error(ErrorKind::kNumerical, "forward_dynamics: N(q) is not positive definite at some state");
    return out;
  }
  Array inverse_dynamics(const Array& q, const Array& qd, const Array& qdd) const {
    const int n = dof();
    const Batch b = common_batch({{&q, "q"}, {&qd, "qd"}, {&qdd, "qdd"}}, n);
    Array out = vectors(b, n);
    auto data = model_->make_data();
    Mat Nm(n, n);
    Vec hv(n), tau(n);
    const double *qp = q.data(), *qdp = qd.data(), *ap = qdd.data();
    double* op = out.mutable_data();
    for_each_state(b, [&](py::ssize_t k) {
      model_->inertia_bias(*data, plant_->theta(), VMap(qp + k * n, n), VMap(qdp + k * n, n), Nm, hv);
      tau.noalias() = Nm * VMap(ap + k * n, n);
      tau += hv;
      OutVec(op + k * n, n) = plant_->R_is_identity() ? tau : Vec(plant_->R_inv() * tau);
    });
    return out;
  }
  /// N, h and their directional derivatives along (dq, dqd).
  py::tuple jvp(const Array& q, const Array& qd, const Array& dq, const Array& dqd) const {
    const int n = dof();
    const Batch b = common_batch({{&q, "q"}, {&qd, "qd"}, {&dq, "dq"}, {&dqd, "dqd"}}, n);
    Array N = matrices(b, n, n), h = vectors(b, n), dN = matrices(b, n, n), dh = vectors(b, n);
    auto data = model_->make_data();
    Mat Nm(n, n), dNm(n, n);
    Vec hv(n), dhv(n);
    const double *qp = q.data(), *qdp = qd.data(), *dqp = dq.data(), *dqdp = dqd.data();
    double *Np = N.mutable_data(), *hp = h.mutable_data(), *dNp = dN.mutable_data(), *dhp = dh.mutable_data();
    for_each_state(b, [&](py::ssize_t k) {
      model_->inertia_bias_jvp(*data, plant_->theta(), VMap(qp + k * n, n), VMap(qdp + k * n, n), VMap(dqp + k * n, n),
                               VMap(dqdp + k * n, n), Nm, hv, dNm, dhv);
      OutMat(Np + k * n * n, n, n) = Nm;
      OutVec(hp + k * n, n) = hv;
      OutMat(dNp + k * n * n, n, n) = dNm;
      OutVec(dhp + k * n, n) = dhv;
    });
    return py::make_tuple(N, h, dN, dh);
  }
  /// dFD/dq and dFD/dqd at fixed u, column by column: dFD[v] = -N^-1 (dN[v] FD + dh[v]).
  py::tuple fd_derivatives(const Array& q, const Array& qd, const Array& u) const {
    const int n = dof();
    const Batch b = common_batch({{&q, "q"}, {&qd, "qd"}, {&u, "u"}}, n);
    Array A = matrices(b, n, n), B = matrices(b, n, n);
    auto data = model_->make_data();
    Mat Nm(n, n), dNm(n, n), Aq(n, n), Aqd(n, n);
    Vec hv(n), dhv(n), a(n), dir(n), zero = Vec::Zero(n), rhs(n);
    Eigen::LLT<Mat> llt(n);
    const double *qp = q.data(), *qdp = qd.data(), *up = u.data();
    double *Ap = A.mutable_data(), *Bp = B.mutable_data();
    bool singular = false;
    for_each_state(b, [&](py::ssize_t k) {
      const VMap qk(qp + k * n, n), qdk(qdp + k * n, n);
      model_->inertia_bias(*data, plant_->theta(), qk, qdk, Nm, hv);
      llt.compute(Nm);
      if (llt.info() != Eigen::Success) {
        singular = true;
        return;
      }
      rhs.noalias() = plant_->R() * VMap(up + k * n, n);
      a = llt.solve(rhs - hv);
      for (int j = 0; j < 2 * n; ++j) {
        dir.setZero();
        dir[j % n] = 1.0;
        if (j < n)
          model_->inertia_bias_jvp(*data, plant_->theta(), qk, qdk, dir, zero, Nm, hv, dNm, dhv);
        else
          model_->inertia_bias_jvp(*data, plant_->theta(), qk, qdk, zero, dir, Nm, hv, dNm, dhv);
        rhs.noalias() = dNm * a;
        rhs += dhv;
        (j < n ? Aq.col(j) : Aqd.col(j - n)) = -llt.solve(rhs);
      }
      OutMat(Ap + k * n * n, n, n) = Aq;
      OutMat(Bp + k * n * n, n, n) = Aqd;
    });
    if (singular)
      throw Error(ErrorKind::kNumerical, "forward_dynamics_derivatives: N(q) is not positive definite at some state");
    return py::make_tuple(A, B);
  }
  Array energy(const Array& q, const Array& qd) const {
    const int n = dof();
    const Batch b = common_batch({{&q, "q"}, {&qd, "qd"}}, n);
    Array out = scalars(b);
    auto data = model_->make_data();
    Mat Nm(n, n);
    Vec hv(n);
    const double *qp = q.data(), *qdp = qd.data();
    double* op = out.mutable_data();
    for_each_state(b, [&](py::ssize_t k) {
      const VMap qk(qp + k * n, n), qdk(qdp + k * n, n);
      model_->inertia_bias(*data, plant_->theta(), qk, qdk, Nm, hv);
      op[k] = 0.5 * qdk.dot(Nm * qdk) + model_->potential_energy(*data, plant_->theta(), qk);
    });
    return out;
  }
  Array potential_energy(const Array& q) const {
    const int n = dof();
    const Batch b = batch_of(q, n, "q");
    Array out = scalars(b);
    auto data = model_->make_data();
    const double* qp = q.data();
    double* op = out.mutable_data();
    for_each_state(
        b, [&](py::ssize_t k) { op[k] = model_->potential_energy(*data, plant_->theta(), VMap(qp + k * n, n)); });
    return out;
  }

  py::dict parameters() const {
    py::dict d;
    const auto& info = model_->parameters();
    for (std::size_t i = 0; i < info.size(); ++i) d[py::str(info[i].name)] = plant_->theta()[static_cast<int>(i)];
    return d;
  }
  std::string repr() const {
    return "<contrail.Model '" + model_->name() + "' of scenario '" + s_->name + "', " + std::to_string(dof()) +
           " degrees of freedom>";
  }
  const Model& model() const { return *model_; }

 private:
  ScenarioPtr s_;
  std::shared_ptr<const Plant> plant_;
  const Model* model_;
};

/// One controller of a scenario, with its own workspace: compute() does not allocate in C++.
class PyController {
 public:
  PyController(ScenarioPtr s, const ControllerSpec* spec)
      : s_(std::move(s)), spec_(spec), ws_(spec->controller->make_workspace()), u_(spec->controller->dof()) {}

  int dof() const { return spec_->controller->dof(); }

  Vec compute(double t, const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd,
              const Eigen::Ref<const Vec>& qr, const Eigen::Ref<const Vec>& qrd, const Eigen::Ref<const Vec>& qrdd) {
    check(q, "q");
    check(qd, "qd");
    check(qr, "qr");
    check(qrd, "qrd");
    check(qrdd, "qrdd");
    spec_->controller->compute(t, q, qd, ReferenceSample{qr, qrd, qrdd}, *ws_, u_);
    return u_;
  }
  py::tuple input_jacobian(double t, const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd,
                           const Eigen::Ref<const Vec>& qr, const Eigen::Ref<const Vec>& qrd,
                           const Eigen::Ref<const Vec>& qrdd) {
    for (const auto* v : {&q, &qd, &qr, &qrd, &qrdd}) check(*v, "state");
    const int n = dof();
    Mat du_dq(n, n), du_dqd(n, n);
    if (!spec_->controller->input_jacobian(t, q, qd, ReferenceSample{qr, qrd, qrdd}, *ws_, u_, du_dq, du_dqd))
      throw Error(ErrorKind::kNumerical, spec_->name + ": input_jacobian: u is not finite at this state");
    return py::make_tuple(Vec(u_), du_dq, du_dqd);
  }
  py::object incremental_gain(const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd,
                              const Eigen::Ref<const Vec>& u) const {
    check(q, "q");
    check(qd, "qd");
    check(u, "u");
    Mat K;
    if (!spec_->controller->incremental_gain(q, qd, u, K)) return py::none();
    return py::cast(K);
  }
  py::dict traits() const {
    const ControllerTraits t = spec_->controller->traits();
    py::dict d;
    d["type"] = t.type;
    d["eps"] = t.eps;
    d["condition"] = std::string(to_string(t.condition));
    d["geodesic"] = t.geodesic;
    d["geodesic_steps"] = t.geodesic_steps;
    d["geodesic_rule"] = t.geodesic_rule;
    d["ultimate_bound"] = t.ultimate_bound;
    if (t.dual_metric.size()) {
      d["dual_metric"] = t.dual_metric;
      d["dual_beta"] = t.dual_beta;
    }
    py::dict p;
    for (const auto& x : t.parameters) {
      if (!x.text.empty())
        p[py::str(x.name)] = x.text;
      else if (x.value.size() == 1)
        p[py::str(x.name)] = x.value(0, 0);
      else
        p[py::str(x.name)] = x.value;
    }
    d["parameters"] = p;
    return d;
  }
  const std::string& name() const { return spec_->name; }
  const std::string& type() const { return spec_->type; }
  std::string repr() const {
    return "<contrail.Controller '" + spec_->name + "' (" + spec_->type + ") of scenario '" + s_->name + "'>";
  }

 private:
  void check(const Eigen::Ref<const Vec>& v, const char* what) const {
    if (v.size() != dof())
      throw Error(ErrorKind::kUsage, spec_->name + ": " + what + ": expected " + std::to_string(dof()) +
                                         " values, got " + std::to_string(v.size()));
  }
  ScenarioPtr s_;
  const ControllerSpec* spec_;
  std::unique_ptr<ControllerWorkspace> ws_;
  Vec u_;
};

/// A fresh true plant (5) of a scenario: parameters (possibly functions of t),
/// disturbances, R; with its own workspace.
class PyTruePlant {
 public:
  explicit PyTruePlant(ScenarioPtr s)
      : s_(std::move(s)), plant_(s_->make_true_plant()), ws_(plant_.make_workspace()), out_(plant_.dof()) {}
  int dof() const { return plant_.dof(); }
  Vec acceleration(double t, const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd,
                   const Eigen::Ref<const Vec>& u) {
    for (const auto* v : {&q, &qd, &u}) check(*v);
    if (!plant_.acceleration(t, q, qd, u, ws_, out_))
      throw Error(ErrorKind::kNumerical,
                  "TruePlant.acceleration: the true inertia is not positive definite at t = " + message_number(t));
    return out_;
  }
  Vec input(double t, const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd,
            const Eigen::Ref<const Vec>& qdd) {
    for (const auto* v : {&q, &qd, &qdd}) check(*v);
    plant_.input(t, q, qd, qdd, ws_, out_);
    return out_;
  }
  Mat inertia(double t, const Eigen::Ref<const Vec>& q) const {
    check(q);
    return plant_.inertia(t, q);
  }
  Vec disturbance(double t, const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd) const {
    check(q);
    check(qd);
    return plant_.disturbance(t, q, qd);
  }
  py::dict parameters(double t) const {
    const Vec theta = plant_.schedule().at(t);
    py::dict d;
    const auto& info = plant_.model().parameters();
    for (std::size_t i = 0; i < info.size(); ++i) d[py::str(info[i].name)] = theta[static_cast<int>(i)];
    return d;
  }
  const Mat& R() const { return plant_.R(); }

 private:
  void check(const Eigen::Ref<const Vec>& v) const {
    if (v.size() != dof())
      throw Error(ErrorKind::kUsage,
                  "TruePlant: expected " + std::to_string(dof()) + " values, got " + std::to_string(v.size()));
  }
  ScenarioPtr s_;
  TruePlant plant_;
  TruePlantWorkspace ws_;
  Vec out_;
};

}  // namespace

py::object make_model(const ScenarioPtr& s) { return py::cast(PyModel(s)); }

const ControllerSpec& find_controller_or_throw(const Scenario& s, const std::string& name) {
  if (const ControllerSpec* spec = s.find_controller(name)) return *spec;
  std::string names;
  for (const auto& c : s.controllers) names += (names.empty() ? "" : ", ") + c.name;
  throw Error(ErrorKind::kUsage,
              s.source + ": controllers: no controller named '" + name + "' (the scenario has " + names + ")");
}

py::object make_controller(const ScenarioPtr& s, const std::string& name) {
  return py::cast(PyController(s, &find_controller_or_throw(*s, name)));
}

py::object make_true_plant(const ScenarioPtr& s) { return py::cast(PyTruePlant(s)); }

void bind_models(py::module_& m) {
  const auto q = py::arg("q"), qd = py::arg("qd");
  py::class_<PyModel>(m, "Model",
                      "The nominal model (4) of a scenario: R u = N(q) qdd + C(q, qd) qd + G(q) at the nominal "
                      "parameters. Every method takes one state (arrays of shape (n,)) or a batch (shape (B, n)) and "
                      "returns the same leading shape. SI units throughout (m, rad, kg, N, N m).")
      .def_property_readonly(
          "name", [](const PyModel& p) { return p.model().name(); }, "Registry name of the model.")
      .def_property_readonly("dof", &PyModel::dof, "Number of degrees of freedom n.")
      .def_property_readonly("parameters", &PyModel::parameters, "Nominal parameter values, by name (theta).")
      .def_property_readonly(
          "theta", [](const PyModel& p) { return Vec(p.plant().theta()); }, "Nominal parameter vector theta.")
      .def_property_readonly(
          "parameter_units",
          [](const PyModel& p) {
            py::dict d;
            for (const auto& x : p.model().parameters()) d[py::str(x.name)] = x.unit;
            return d;
          },
          "SI unit of each parameter, by name.")
      .def_property_readonly(
          "R", [](const PyModel& p) { return Mat(p.plant().R()); }, "Input matrix R (n x n, full rank).")
      .def_property_readonly(
          "coordinate_names", [](const PyModel& p) { return p.model().coordinate_names(); },
          "Names of the generalised coordinates.")
      .def_property_readonly(
          "coordinate_units", [](const PyModel& p) { return p.model().coordinate_units(); },
          "Units of the generalised coordinates (m or rad).")
      .def_property_readonly(
          "exact_derivatives", [](const PyModel& p) { return p.model().exact_derivatives(); },
          "True when the derivatives are exact (automatic differentiation), not finite differences.")
      .def("N", &PyModel::N, q, "Inertia matrix N(q) (n x n, symmetric positive definite) of (4).")
      .def("C", &PyModel::C, q, qd, "Coriolis/centripetal matrix C(q, qd) of (4), with dN/dt - 2C skew.")
      .def("G", &PyModel::G, q, "Gravity vector G(q) = dV/dq of (4).")
      .def("h", &PyModel::h, q, qd, "Bias h(q, qd) = C(q, qd) qd + G(q).")
      .def("forward_dynamics", &PyModel::forward_dynamics, q, qd, py::arg("u"),
           "qdd = N(q)^-1 (R u - h(q, qd)): the acceleration of (4) under input u. Raises "
           "contrail.NumericalError where N(q) is not positive definite.")
      .def("inverse_dynamics", &PyModel::inverse_dynamics, q, qd, py::arg("qdd"),
           "u = R^-1 (N(q) qdd + h(q, qd)): the input of (4) that gives acceleration qdd.")
      .def("inertia_bias_jvp", &PyModel::jvp, q, qd, py::arg("dq"), py::arg("dqd"),
           "(N, h, dN, dh): N(q), h(q, qd) and their directional derivatives along (dq, dqd), "
           "dN = sum_k dN/dq_k dq_k and dh = dh/dq dq + dh/dqd dqd (exact where exact_derivatives).")
      .def("forward_dynamics_derivatives", &PyModel::fd_derivatives, q, qd, py::arg("u"),
           "(dFD/dq, dFD/dqd) at fixed u (n x n each): the exact Jacobian of forward_dynamics, "
           "dFD[v] = -N^-1 (dN[v] qdd + dh[v]) column by column.")
      .def("energy", &PyModel::energy, q, qd, "Total energy 0.5 qd' N(q) qd + V(q) [J].")
      .def("potential_energy", &PyModel::potential_energy, q, "Potential energy V(q) [J], with G = dV/dq.")
      .def("__repr__", &PyModel::repr);

  const auto ref_args =
      std::make_tuple(py::arg("t"), py::arg("q"), py::arg("qd"), py::arg("qr"), py::arg("qrd"), py::arg("qrdd"));
  py::class_<PyController>(m, "Controller",
                           "One controller of a scenario with its own workspace, for a user's loop or simulator. "
                           "Not to be shared between threads (make one per thread with Scenario.controller).")
      .def_property_readonly("name", &PyController::name, "The controller's name in the scenario.")
      .def_property_readonly("type", &PyController::type, "Registry type, e.g. 'cbr_direct', 'lbr'.")
      .def_property_readonly("dof", &PyController::dof, "Number of inputs n.")
      .def_property_readonly("traits", &PyController::traits,
                             "What the controller is: eps (Assumption 2), the paper condition that describes its "
                             "gain ('theorem1_17', 'theorem2_22', 'theorem3_25' or 'none'), the geodesic quadrature "
                             "of (24), the gains by their scenario names.")
      .def("compute", &PyController::compute, std::get<0>(ref_args), std::get<1>(ref_args), std::get<2>(ref_args),
           std::get<3>(ref_args), std::get<4>(ref_args), std::get<5>(ref_args),
           "u(t, q, qd) for the reference (qr, qrd, qrdd) at time t [s]: for CBR the geodesic integral "
           "of K delta_x (24) plus the nominal input. Arrays of n values; returns the input u (n,).")
      .def("input_jacobian", &PyController::input_jacobian, std::get<0>(ref_args), std::get<1>(ref_args),
           std::get<2>(ref_args), std::get<3>(ref_args), std::get<4>(ref_args), std::get<5>(ref_args),
           "(u, du/dq, du/dqd): the input and its exact derivatives (n x n each) where the controller has "
           "them, else central differences.")
      .def("incremental_gain", &PyController::incremental_gain, py::arg("q"), py::arg("qd"), py::arg("u"),
           "The incremental gain K(x, u) (n x 2n) of (16), (21) or (25), or None for controllers without one.")
      .def("__repr__", &PyController::repr);

  py::class_<PyTruePlant>(m, "TruePlant",
                          "A fresh copy of a scenario's true plant (5): its parameters (constants or functions of "
                          "t), its disturbances F(t, q, qd) and R, with its own workspace.")
      .def_property_readonly("dof", &PyTruePlant::dof)
      .def_property_readonly(
          "R", [](const PyTruePlant& p) { return Mat(p.R()); }, "Input matrix R.")
      .def("acceleration", &PyTruePlant::acceleration, py::arg("t"), q, qd, py::arg("u"),
           "qdd = N^(q)^-1 (R u - h^(q, qd) - F^(t, q, qd)) [m/s^2, rad/s^2] of the true plant (5).")
      .def("input", &PyTruePlant::input, py::arg("t"), q, qd, py::arg("qdd"),
           "u = R^-1 (N^(q) qdd + h^(q, qd) + F^(t, q, qd)): the input under which the true plant has acceleration "
           "qdd.")
      .def("inertia", &PyTruePlant::inertia, py::arg("t"), q, "The true inertia N^(q) at time t.")
      .def("disturbance", &PyTruePlant::disturbance, py::arg("t"), q, qd, "The disturbance F^(t, q, qd).")
      .def("parameters", &PyTruePlant::parameters, py::arg("t") = 0.0, "The true parameters at time t, by name.");
}

}  // namespace contrail::python
