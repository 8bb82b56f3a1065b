#include "contrail/models/model.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <mutex>
#include <sstream>

#include "contrail/core/error.hpp"
#include "contrail/models/builtin.hpp"

namespace contrail {

std::vector<std::string> Model::coordinate_names() const {
  std::vector<std::string> names;
  // Appended, not `"q" + std::to_string(...)`: GCC 12 reports a false -Wrestrict
  // inside libstdc++ for that operator+ once inlined here (GCC bug 105329).
  for (int i = 0; i < dof(); ++i) names.push_back(std::string("q").append(std::to_string(i + 1)));
  return names;
}

std::vector<std::string> Model::coordinate_units() const { return std::vector<std::string>(dof(), ""); }

int Model::parameter_index(std::string_view name) const {
  const auto& ps = parameters();
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (ps[i].name == name) return static_cast<int>(i);
  return -1;
}

void Model::validate_parameters(CVecRef theta, const std::string& where) const {
  const auto& ps = parameters();
  if (theta.size() != static_cast<Eigen::Index>(ps.size())) {
    std::ostringstream os;
    os << where << ": model '" << name() << "' has " << ps.size() << " parameters, got " << theta.size();
    throw_usage(os.str());
  }
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const double v = theta[static_cast<Eigen::Index>(i)];
    if (!std::isfinite(v)) throw_usage(where + "." + ps[i].name + ": must be finite (got " + std::to_string(v) + ")");
    if (ps[i].positive && !(v > 0.0)) {
      std::ostringstream os;
      os << where << "." << ps[i].name << ": must be > 0 (got " << v << ")";
      throw_usage(os.str());
    }
    if (!ps[i].positive && ps[i].nonnegative && !(v >= 0.0)) {
      std::ostringstream os;
      os << where << "." << ps[i].name << ": must be >= 0 (got " << v << ")";
      throw_usage(os.str());
    }
  }
}

bool Model::incremental_geodesic(ModelData&, const GeodesicIntegral<double>&, double*) const { return false; }
bool Model::incremental_geodesic_dual(ModelData&, const GeodesicIntegral<Dual>&, Dual*) const { return false; }
bool Model::incremental_geodesic_dual4(ModelData&, const GeodesicIntegral<DualN<4>>&, DualN<4>*) const { return false; }
bool Model::inertia_bias_dual4(ModelData&, CVecRef, const DualN<4>*, const DualN<4>*, DualN<4>*, DualN<4>*) const {
  return false;
}

SineCosine sine_cosine(double x) { return {std::sin(x), std::cos(x)}; }

// --- model data -----------------------------------------------------------------

/// Scratch of Model's default (central-difference) implementations.
struct ModelData::Defaults {
  explicit Defaults(int n)
      : n(n),
        qp(n),
        qm(n),
        qdp(n),
        qdm(n),
        hp(n),
        hm(n),
        h(n),
        dh(n),
        a(n),
        Np(n, n),
        Nm(n, n),
        N(n, n),
        dN(n, n),
        llt(n) {}
  int n;
  Vec qp, qm, qdp, qdm, hp, hm;  // inertia_bias_jvp
  Vec h, dh, a;                  // incremental_kernel
  Mat Np, Nm;                    // inertia_bias_jvp
  Mat N, dN;                     // incremental_kernel
  Eigen::LLT<Mat> llt;           // incremental_kernel
};

ModelData::ModelData(int default_dof) {
  if (default_dof > 0) defaults_ = std::make_unique<Defaults>(default_dof);
}

ModelData::~ModelData() = default;

void throw_foreign_model_data(const Model& model) {
  throw Error(ErrorKind::kInternal, std::string("model '").append(model.name()) +
                                        "': an evaluation was given a data made by another model "
                                        "(use this model's make_data())");
}

std::unique_ptr<ModelData> Model::make_data() const { return std::make_unique<ModelData>(dof()); }

ModelData::Defaults& Model::defaults(ModelData& data) const {
  if (!data.defaults_ || data.defaults_->n != dof()) [[unlikely]]
    throw_foreign_model_data(*this);
  return *data.defaults_;
}

void Model::inertia_bias_jvp(ModelData& data, CVecRef theta, CVecRef q, CVecRef qd, CVecRef dq, CVecRef dqd, MatRef N,
                             VecRef h, MatRef dN, VecRef dh) const {
  // Central differences with a step scaled to the direction's size.
  ModelData::Defaults& s = defaults(data);
  const double scale = std::max(1.0, std::sqrt(dq.squaredNorm() + dqd.squaredNorm()));
  const double eps = 1e-6 / scale;
  s.qp = q + eps * dq;
  s.qm = q - eps * dq;
  s.qdp = qd + eps * dqd;
  s.qdm = qd - eps * dqd;
  inertia_bias(data, theta, s.qp, s.qdp, s.Np, s.hp);
  inertia_bias(data, theta, s.qm, s.qdm, s.Nm, s.hm);
  inertia_bias(data, theta, q, qd, N, h);
  dN = (s.Np - s.Nm) / (2.0 * eps);
  dh = (s.hp - s.hm) / (2.0 * eps);
}

bool Model::incremental_kernel(ModelData& data, const double* theta, const double* q, const double* qd,
                               const double* dq, const double* dqd, const double* Ru, const double* v,
                               double* w) const {
  ModelData::Defaults& s = defaults(data);
  const int n = s.n;
  const auto p = static_cast<Eigen::Index>(parameters().size());
  using CMap = Eigen::Map<const Vec>;
  inertia_bias_jvp(data, CMap(theta, p), CMap(q, n), CMap(qd, n), CMap(dq, n), CMap(dqd, n), s.N, s.h, s.dN, s.dh);
  s.llt.compute(s.N);
  if (s.llt.info() != Eigen::Success) return false;
  s.a = CMap(Ru, n) - s.h;
  s.llt.solveInPlace(s.a);
  Eigen::Map<Vec> wm(w, n);
  wm = s.dh;
  wm.noalias() += s.dN * s.a;
  wm.noalias() -= s.N * CMap(v, n);
  return true;
}

bool Model::incremental_kernel_dual(ModelData&, const double*, const Dual*, const Dual*, const Dual*, const Dual*,
                                    const Dual*, const Dual*, Dual*) const {
  return false;
}

// --- built-in models --------------------------------------------------------

const std::vector<ParameterInfo>& CartPendulum::parameters() const {
  static const std::vector<ParameterInfo> p = {
      {"M", "kg", true, "cart mass"},
      {"m", "kg", true, "pendulum mass"},
      {"l", "m", true, "pendulum length"},
      {"g", "m/s^2", false, "gravitational acceleration"},
  };
  return p;
}

double CartPendulum::potential_energy(ModelData& data, CVecRef th, CVecRef q) const {
  data_of(data);  // checks that the data is this model's
  return th[km] * th[kg] * th[kl] * std::sin(q[1]);
}

const std::vector<ParameterInfo>& TwoLinkArm::parameters() const {
  static const std::vector<ParameterInfo> p = {
      {"m1", "kg", true, "mass of link 1"},
      {"m2", "kg", true, "mass of link 2"},
      {"l1", "m", true, "length of link 1"},
      {"l2", "m", true, "length of link 2"},
      {"lc1", "m", true, "distance from joint 1 to the centre of mass of link 1"},
      {"lc2", "m", true, "distance from joint 2 to the centre of mass of link 2"},
      {"I1", "kg m^2", true, "inertia of link 1 about its centre of mass"},
      {"I2", "kg m^2", true, "inertia of link 2 about its centre of mass"},
      {"g", "m/s^2", false, "gravitational acceleration (along -y)"},
  };
  return p;
}

double TwoLinkArm::potential_energy(ModelData& data, CVecRef th, CVecRef q) const {
  data_of(data);  // checks that the data is this model's
  const double m1 = th[km1], m2 = th[km2], l1 = th[kl1], lc1 = th[klc1], lc2 = th[klc2], g = th[kg];
  return (m1 * lc1 + m2 * l1) * g * std::sin(q[0]) + m2 * lc2 * g * std::sin(q[0] + q[1]);
}

LinearModel::LinearModel(int n) : n_(n) {
  if (n < 1) throw_usage("model.dof: the linear model needs dof >= 1 (got " + std::to_string(n) + ")");
  // Appended, not `"m" + std::to_string(i)`: see coordinate_names (GCC bug 105329).
  const auto indexed = [](const char* prefix, int i) { return std::string(prefix).append(std::to_string(i)); };
  for (int i = 1; i <= n; ++i) params_.push_back({indexed("m", i), "kg", true, indexed("mass of coordinate ", i)});
  for (int i = 1; i <= n; ++i)
    params_.push_back({indexed("d", i), "N s/m", false, indexed("viscous damping of coordinate ", i)});
  for (int i = 1; i <= n; ++i)
    params_.push_back({indexed("k", i), "N/m", false, indexed("stiffness of coordinate ", i)});
}

double LinearModel::potential_energy(ModelData& data, CVecRef th, CVecRef q) const {
  data_of(data);  // checks that the data is this model's
  double v = 0.0;
  for (int i = 0; i < n_; ++i) v += 0.5 * th[2 * n_ + i] * q[i] * q[i];
  return v;
}

namespace {

struct ModelRegistry {
  std::mutex mutex;
  std::vector<ModelType> types;
  ModelRegistry() {
    // The built-in models: one line each (a new model: its files plus one line here).
    types.push_back({"cart_pendulum", "vehicle with an inverted pendulum (the paper's Section V), docs/method.md §3.1",
                     false, [](int) { return std::make_shared<CartPendulum>(); }});
    types.push_back({"two_link_arm", "planar two-link arm, docs/method.md §3.2", false,
                     [](int) { return std::make_shared<TwoLinkArm>(); }});
    types.push_back({"linear", "decoupled mass-spring-dampers with model.dof coordinates, docs/method.md §3.3", true,
                     [](int dof) { return std::make_shared<LinearModel>(dof > 0 ? dof : 1); }});
    types.push_back({"urdf",
                     "a serial robot from a URDF file (model.file), docs/method.md §3.4",
                     false,
                     [](int) -> std::shared_ptr<const Model> {
                       throw_usage(
                           "the urdf model is read from its file: give model.file in a scenario, or call "
                           "load_urdf_model (contrail/io/urdf.hpp)");
                     },
                     {"file", "gravity", "payload"}});
  }
};

ModelRegistry& model_registry() {
  static ModelRegistry r;
  return r;
}

}  // namespace

void register_model_type(ModelType type) {
  if (type.name.empty() || !type.make) throw Error(ErrorKind::kInternal, "register_model_type: empty name or factory");
  ModelRegistry& r = model_registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  for (auto& t : r.types) {
    if (t.name == type.name) {
      t = std::move(type);
      return;
    }
  }
  r.types.push_back(std::move(type));
}

std::vector<ModelType> registered_model_types() {
  ModelRegistry& r = model_registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  return r.types;
}

bool find_model_type(const std::string& name, ModelType* out) {
  ModelRegistry& r = model_registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  for (const auto& t : r.types) {
    if (t.name == name) {
      if (out) *out = t;
      return true;
    }
  }
  return false;
}

std::vector<std::string> builtin_model_names() {
  std::vector<std::string> names;
  for (const auto& t : registered_model_types()) names.push_back(t.name);
  return names;
}

std::shared_ptr<const Model> make_model(const std::string& name, int dof) {
  ModelType t;
  if (!find_model_type(name, &t)) {
    std::string list;
    for (const auto& n : builtin_model_names()) list += (list.empty() ? "" : ", ") + n;
    throw_usage("model.type: unknown model '" + name + "' (expected one of: " + list + ")");
  }
  return t.make(t.takes_dof ? dof : 0);
}

bool Model::eval_interval(const Interval*, const DualT<Interval>*, const DualT<Interval>*, DualT<Interval>*,
                          DualT<Interval>*, DualT<Interval>*) const {
  return false;
}

bool Model::incremental_kernel_interval(const double*, const DualT<Interval>*, const DualT<Interval>*,
                                        const DualT<Interval>*, const DualT<Interval>*, const DualT<Interval>*,
                                        const DualT<Interval>*, DualT<Interval>*) const {
  return false;
}

}  // namespace contrail
