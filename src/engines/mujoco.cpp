/// @file
/// MuJoCo as the true plant (engines/mujoco.hpp). Compiled with MuJoCo when
/// CMake found it (CONTRAIL_WITH_MUJOCO), else as the stubs at the end.

#include "contrail/engines/mujoco.hpp"

#include "contrail/core/error.hpp"

#if CONTRAIL_WITH_MUJOCO

#include <mujoco/mujoco.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <vector>

#include "contrail/controllers/controller.hpp"
#include "contrail/models/true_plant.hpp"
#include "contrail/references/reference.hpp"
#include "engines/mujoco_library.hpp"
#if CONTRAIL_MUJOCO_RENDER
#include "engines/mujoco_render.hpp"
#endif

namespace contrail {

namespace {

/// MuJoCo's functions (loaded on first use: engines/mujoco_library.hpp).
inline const detail::MujocoLibrary& mjl() { return detail::mujoco_library(); }

struct ModelDeleter {
  void operator()(mjModel* m) const { mjl().mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mjl().mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, DataDeleter>;

/// MuJoCo prints its warnings to stdout by default; contrail reads them from
/// mjData::warning instead, so that the CLI's output stays its own.
void quiet_warnings() {
  static std::once_flag once;
  std::call_once(once, [] { *mjl().user_warning = [](const char*) {}; });
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_usage(path + ": cannot read the file");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// `xml` without the elements <tag ...>...</tag> and <tag .../>.
std::string without_elements(const std::string& xml, const std::string& tag) {
  std::string out;
  std::size_t from = 0;
  const std::string open = "<" + tag;
  for (auto at = xml.find(open, from); at != std::string::npos; at = xml.find(open, from)) {
    const char next = at + open.size() < xml.size() ? xml[at + open.size()] : '\0';
    if (next != ' ' && next != '>' && next != '/' && next != '\n' && next != '\t' && next != '\r') {
      out += xml.substr(from, at + open.size() - from);
      from = at + open.size();
      continue;
    }
    out += xml.substr(from, at - from);
    const auto tag_end = xml.find('>', at);
    if (tag_end == std::string::npos) return out;  // malformed: MuJoCo's parser says where
    if (xml[tag_end - 1] == '/') {
      from = tag_end + 1;
      continue;
    }
    const auto close = xml.find("</" + tag + ">", tag_end);
    from = close == std::string::npos ? xml.size() : close + tag.size() + 3;
  }
  return out + xml.substr(from);
}

/// The URDF text as MuJoCo gets it: no geometry (its meshes are often package://
/// paths MuJoCo cannot resolve, and the inertials are contrail's anyway), every
/// link a body of its own (fusestatic="false"), no inertia from geoms.
std::string urdf_for_mujoco(const std::string& xml) {
  std::string text = without_elements(without_elements(xml, "visual"), "collision");
  text = without_elements(text, "mujoco");  // the file's own MuJoCo options: replaced
  const auto robot = text.find("<robot");
  const auto end = robot == std::string::npos ? robot : text.find('>', robot);
  if (end == std::string::npos) return text;
  return text.substr(0, end + 1) +
         "<mujoco><compiler fusestatic=\"false\" discardvisual=\"true\" inertiafromgeom=\"false\"/></mujoco>" +
         text.substr(end + 1);
}

/// The model of `path`: an MJCF file as it is, a URDF through urdf_for_mujoco
/// (compiled from memory, MuJoCo's virtual file system).
MjModelPtr load(const std::string& path, bool* is_urdf) {
  const std::string text = read_file(path);
  *is_urdf = text.find("<robot") != std::string::npos && text.find("<mujoco") == std::string::npos;
  char message[1000] = "";
  MjModelPtr m;
  if (*is_urdf) {
    const std::string input = urdf_for_mujoco(text);
    auto vfs = std::make_unique<mjVFS>();  // ~2 MB of file names: not on the stack
    mjl().mj_defaultVFS(vfs.get());
    const char* name = "contrail_plant.urdf";
    if (mjl().mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(input.size())) != 0)
      throw_usage(path + ": cannot place the file in MuJoCo's virtual file system");
    const int file = mjl().mj_findFileVFS(vfs.get(), name);
    std::memcpy(vfs->filedata[file], input.data(), input.size());
    m.reset(mjl().mj_loadXML(name, vfs.get(), message, sizeof message));
    mjl().mj_deleteVFS(vfs.get());
  } else {
    m.reset(mjl().mj_loadXML(path.c_str(), nullptr, message, sizeof message));
  }
  if (!m) {
    std::string why = message;
    std::replace(why.begin(), why.end(), '\n', ' ');
    while (!why.empty() && why.back() == ' ') why.pop_back();
    throw_usage(path + ": MuJoCo cannot load it: " + (why.empty() ? "no reason given" : why));
  }
  return m;
}

std::string object_name(const mjModel& m, mjtObj type, int id, const char* what) {
  const char* name = mjl().mj_id2name(&m, type, id);
  return name && *name ? std::string(name) : std::string("(unnamed ") + what + " " + std::to_string(id) + ")";
}

/// One inertial contribution to a MuJoCo body, in the body's frame.
struct Contribution {
  int mass = -1;          ///< index of the mass in theta
  int com = -1;           ///< index of com.x (y, z follow)
  int inertia = -1;       ///< index of ixx (ixy ixz iyy iyz izz follow, then the scale), -1: a point mass
  Eigen::Matrix3d frame;  ///< the inertial frame in the link's frame
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< the link's frame in the body's frame
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

/// The bodies whose inertial values come from theta, and how.
struct BodyMap {
  std::vector<int> bodies;                       ///< MuJoCo body ids
  std::vector<std::vector<Contribution>> parts;  ///< per body (empty: massless)
};

class MujocoEngine final : public PlantEngine {
 public:
  MujocoEngine(std::shared_ptr<const RigidBodyModel> model, CVecRef theta, MujocoPlantOptions options)
      : model_(std::move(model)), options_(std::move(options)) {
    quiet_warnings();
    const std::string& file = options_.file;
    bool urdf = false;
    proto_ = load(file, &urdf);
    mjModel& m = *proto_;
    const RigidBodyChain& chain = model_->chain();
    const int n = model_->dof();
    // Joints, by name.
    std::vector<bool> matched(static_cast<std::size_t>(m.njnt), false);
    for (const auto& joint : chain.joints) {
      const int id = mjl().mj_name2id(&m, mjOBJ_JOINT, joint.name.c_str());
      if (id < 0) throw_usage(file + ": joint '" + joint.name + "' of the model is not a joint of the MuJoCo model");
      matched[static_cast<std::size_t>(id)] = true;
      const bool prismatic = joint.type == RigidBodyJoint::Type::kPrismatic;
      if (m.jnt_type[id] != (prismatic ? mjJNT_SLIDE : mjJNT_HINGE))
        throw_usage(file + ": joint '" + joint.name + "' is " + (prismatic ? "prismatic" : "revolute") +
                    " in the model but a MuJoCo " +
                    (m.jnt_type[id] == mjJNT_SLIDE   ? "slide"
                     : m.jnt_type[id] == mjJNT_HINGE ? "hinge"
                     : m.jnt_type[id] == mjJNT_BALL  ? "ball"
                                                     : "free") +
                    " joint in the file");
      qpos_.push_back(m.jnt_qposadr[id]);
      dof_.push_back(m.jnt_dofadr[id]);
    }
    for (int id = 0; id < m.njnt; ++id)
      if (!matched[static_cast<std::size_t>(id)])
        throw_usage(file + ": the MuJoCo model's joint '" + object_name(m, mjOBJ_JOINT, id, "joint") +
                    "' is not a coordinate of the model (" + std::to_string(m.nv) + " degrees of freedom against " +
                    std::to_string(n) + ")");
    // Actuators: one motor per joint at most.
    actuator_.assign(static_cast<std::size_t>(n), -1);
    for (int a = 0; a < m.nu; ++a) {
      const std::string name = object_name(m, mjOBJ_ACTUATOR, a, "actuator");
      if (m.actuator_trntype[a] != mjTRN_JOINT || m.actuator_dyntype[a] != mjDYN_NONE ||
          m.actuator_gaintype[a] != mjGAIN_FIXED || m.actuator_biastype[a] != mjBIAS_NONE)
        throw_usage(file + ": actuator '" + name +
                    "': only motors on a joint (fixed gain, no bias, no activation dynamics) take contrail's input");
      const int jid = m.actuator_trnid[2 * a];
      const auto it = std::find(dof_.begin(), dof_.end(), m.jnt_dofadr[jid]);
      const auto i = static_cast<std::size_t>(it - dof_.begin());
      if (actuator_[i] >= 0)
        throw_usage(file + ": actuator '" + name + "': joint '" + chain.joints[i].name + "' has a motor already ('" +
                    object_name(m, mjOBJ_ACTUATOR, actuator_[i], "actuator") + "')");
      const double scale = m.actuator_gainprm[a * mjNGAIN] * m.actuator_gear[a * 6];
      if (!(std::abs(scale) > 0.0))
        throw_usage(file + ": actuator '" + name + "': its gain x gear is 0, so it can apply no force");
      actuator_[i] = a;
    }
    // Inertial values: every body named like a link of the chain, and the
    // bodies that the merged links and the payload join.
    map_bodies(m, chain, file);
    // The engine's settings.
    m.opt.gravity[0] = chain.gravity[0];
    m.opt.gravity[1] = chain.gravity[1];
    m.opt.gravity[2] = chain.gravity[2];
    if (urdf) m.opt.disableflags |= mjDSBL_CONTACT;
    if (options_.integrator == "rk4")
      m.opt.integrator = mjINT_RK4;
    else if (options_.integrator == "euler")
      m.opt.integrator = mjINT_EULER;
    else if (options_.integrator == "implicit")
      m.opt.integrator = mjINT_IMPLICIT;
    else
      throw_usage("plant.integrator: unknown MuJoCo integrator '" + options_.integrator + "' (expected " +
                  mujoco_integrators() + ")");
    if (!options_.extras) {
      for (int j = 0; j < m.nv; ++j) m.dof_damping[j] = m.dof_armature[j] = m.dof_frictionloss[j] = 0.0;
      for (int j = 0; j < m.njnt; ++j) {
        m.jnt_limited[j] = 0;
        m.jnt_stiffness[j] = 0.0;
      }
      for (int a = 0; a < m.nu; ++a) m.actuator_ctrllimited[a] = m.actuator_forcelimited[a] = 0;
    }
    has_extras_ = false;
    for (int j = 0; j < m.nv; ++j)
      has_extras_ = has_extras_ || m.dof_damping[j] != 0.0 || m.dof_armature[j] != 0.0 || m.dof_frictionloss[j] != 0.0;
    for (int j = 0; j < m.njnt; ++j) has_extras_ = has_extras_ || m.jnt_limited[j] || m.jnt_stiffness[j] != 0.0;
    for (int a = 0; a < m.nu; ++a) has_extras_ = has_extras_ || m.actuator_ctrllimited[a] || m.actuator_forcelimited[a];
    check_dynamics(theta);
  }

  std::string name() const override { return "mujoco"; }
  std::string describe() const override {
    std::ostringstream os;
    os << "MuJoCo " << mjl().mj_versionString() << ": " << options_.file << ", " << options_.integrator;
    if (options_.timestep > 0.0) os << ", step " << options_.timestep << " s";
    os << (options_.extras ? (has_extras_ ? ", with the file's extras" : "") : ", extras off");
    return os.str();
  }

  double step_of(const SimulationOptions& o) const { return options_.timestep > 0.0 ? options_.timestep : o.dt; }

  /// The whole number of steps of length h in `span`, or -1 when it is not one.
  static long multiple(double span, double h) {
    const double k = std::round(span / h);
    if (!(k >= 1.0) || std::abs(k * h - span) > 1e-9 * span) return -1;
    return static_cast<long>(k);
  }

  void validate(const SimulationOptions& o) const override {
    const double h = step_of(o);
    const std::string key = options_.timestep > 0.0 ? "plant.timestep" : "simulation.dt";
    auto fmt = [](double x) {
      std::ostringstream os;
      os << x;
      return os.str();
    };
    if (!(h > 0.0) || !std::isfinite(h)) throw_usage(key + ": MuJoCo's step must be > 0 (got " + fmt(h) + ")");
    if (multiple(o.horizon, h) < 0)
      throw_usage("simulation.horizon: " + fmt(o.horizon) + " s is not a whole number of MuJoCo steps of " + fmt(h) +
                  " s (" + key + ")");
    if (multiple(o.output_dt, h) < 0)
      throw_usage("simulation.output_dt: " + fmt(o.output_dt) + " s is not a whole number of MuJoCo steps of " +
                  fmt(h) + " s (" + key + ")");
    if (o.control_rate > 0.0 && multiple(1.0 / o.control_rate, h) < 0)
      throw_usage("simulation.control_rate: its period " + fmt(1.0 / o.control_rate) +
                  " s is not a whole number of MuJoCo steps of " + fmt(h) + " s (" + key + ")");
    if (static_cast<double>(multiple(o.horizon, h)) > static_cast<double>(o.max_steps))
      throw_usage("simulation.max_steps: the horizon takes " + std::to_string(multiple(o.horizon, h)) +
                  " MuJoCo steps, more than " + std::to_string(o.max_steps));
  }

  SimulationResult simulate(const TruePlant& plant, const Reference& ref, const Controller& ctrl, CVecRef q0,
                            CVecRef qd0, const SimulationOptions& o, Observer& obs) const override;

  bool limits_input() const override {
    for (int a = 0; a < proto_->nu; ++a)
      if (proto_->actuator_ctrllimited[a] || proto_->actuator_forcelimited[a]) return true;
    return false;
  }

  /// A copy of the prototype with the parameters theta applied.
  MjModelPtr instantiate(CVecRef theta) const {
    MjModelPtr m(mjl().mj_copyModel(nullptr, proto_.get()));
    if (!m) throw Error(ErrorKind::kInternal, "MuJoCo: cannot copy the model (out of memory)");
    apply(*m, theta);
    return m;
  }

  /// Writes theta's inertial values into the bodies of `m` (class comment).
  void apply(mjModel& m, CVecRef theta) const {
    for (std::size_t k = 0; k < bodies_.bodies.size(); ++k) {
      const int b = bodies_.bodies[k];
      double mass = 0.0;
      Eigen::Vector3d first = Eigen::Vector3d::Zero();
      Eigen::Matrix3d J = Eigen::Matrix3d::Zero();  // about the body's origin
      for (const Contribution& c : bodies_.parts[k]) {
        const double mc = theta[c.mass];
        const Eigen::Vector3d p =
            c.rotation * Eigen::Vector3d(theta[c.com], theta[c.com + 1], theta[c.com + 2]) + c.translation;
        Eigen::Matrix3d Ic = Eigen::Matrix3d::Zero();
        if (c.inertia >= 0) {
          const double* e = theta.data() + c.inertia;
          Eigen::Matrix3d I;
          I << e[0], e[1], e[2], e[1], e[3], e[4], e[2], e[4], e[5];
          const Eigen::Matrix3d Rf = c.rotation * c.frame;
          Ic = e[6] * (Rf * I * Rf.transpose());
        }
        mass += mc;
        first += mc * p;
        J += Ic + mc * (p.squaredNorm() * Eigen::Matrix3d::Identity() - p * p.transpose());
      }
      double* quat = m.body_iquat + 4 * b;
      if (!(mass > 0.0)) {
        m.body_mass[b] = 0.0;
        for (int a = 0; a < 3; ++a) m.body_ipos[3 * b + a] = m.body_inertia[3 * b + a] = 0.0;
        quat[0] = 1.0, quat[1] = quat[2] = quat[3] = 0.0;
        continue;
      }
      const Eigen::Vector3d c = first / mass;
      const Eigen::Matrix3d Ic = J - mass * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (Ic + Ic.transpose()));
      Eigen::Matrix3d V = eig.eigenvectors();
      if (V.determinant() < 0.0) V.col(2) = -V.col(2);
      const Eigen::Quaterniond q(V);
      m.body_mass[b] = mass;
      for (int a = 0; a < 3; ++a) {
        m.body_ipos[3 * b + a] = c[a];
        m.body_inertia[3 * b + a] = std::max(0.0, eig.eigenvalues()[a]);
      }
      quat[0] = q.w(), quat[1] = q.x(), quat[2] = q.y(), quat[3] = q.z();
    }
  }

  const std::vector<int>& qpos() const { return qpos_; }
  const std::vector<int>& dof() const { return dof_; }

 private:
  void map_bodies(const mjModel& m, const RigidBodyChain& chain, const std::string& file) {
    std::map<int, std::vector<Contribution>> parts;
    auto body_of = [&](const std::string& link) { return mjl().mj_name2id(&m, mjOBJ_BODY, link.c_str()); };
    // The links of the moving bodies: their own MuJoCo body (zeroed first), or merged.
    for (const auto& j : chain.joints) {
      const int b = body_of(j.child_link);
      if (b < 0)
        throw_usage(file + ": link '" + j.child_link + "' (moved by joint '" + j.name +
                    "') is not a body of the MuJoCo model");
      parts[b];
    }
    for (const auto& l : chain.links) {
      Contribution c;
      c.mass = model_->parameter_index("links." + l.link + ".mass");
      c.com = c.mass + 1;
      c.inertia = c.mass + 4;
      c.frame = l.frame;
      int b = body_of(l.link);
      if (b < 0) {  // merged into its moving body by the file
        b = body_of(chain.joints[static_cast<std::size_t>(l.body)].child_link);
        c.rotation = l.rotation;
        c.translation = l.translation;
      }
      parts[b].push_back(c);
    }
    if (chain.has_payload) {
      const auto& pl = chain.payload;
      Contribution c;
      c.mass = model_->parameter_index("payload.mass");
      c.com = c.mass + 1;
      c.frame = Eigen::Matrix3d::Identity();
      int b = body_of(pl.link);
      if (b < 0) {
        b = body_of(chain.joints[static_cast<std::size_t>(pl.body)].child_link);
        c.rotation = pl.rotation;
        c.translation = pl.translation;
      }
      parts[b].push_back(c);
    }
    for (auto& [b, list] : parts) {
      if (m.body_weldid[b] == 0) continue;  // fixed to the world: no part in the dynamics
      bodies_.bodies.push_back(b);
      bodies_.parts.push_back(std::move(list));
    }
  }

  /// N and h of the file (with theta) against the model's at three states.
  void check_dynamics(CVecRef theta) const {
    const int n = model_->dof();
    MjModelPtr m = instantiate(theta);
    MjDataPtr d(mjl().mj_makeData(m.get()));
    auto data = model_->make_data();
    Mat N(n, n), Nm(n, n), full(n, n);
    Vec h(n), hm(n), q(n), qd(n);
    std::mt19937 rng(20261214);
    std::uniform_real_distribution<double> U(-1.0, 1.0);
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < n; ++i) {
        q[i] = k == 0 ? 0.0 : U(rng);
        qd[i] = k == 0 ? 0.0 : U(rng);
      }
      for (int i = 0; i < m->nq; ++i) d->qpos[i] = m->qpos0[i];
      for (int i = 0; i < n; ++i) {
        d->qpos[qpos_[static_cast<std::size_t>(i)]] = q[i];
        d->qvel[dof_[static_cast<std::size_t>(i)]] = qd[i];
      }
      mjl().mj_forward(m.get(), d.get());
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> M(m->nv, m->nv);
      mjl().mj_fullM(m.get(), M.data(), d->qM);
      for (int i = 0; i < n; ++i) {
        const int di = dof_[static_cast<std::size_t>(i)];
        hm[i] = d->qfrc_bias[di];
        for (int j = 0; j < n; ++j) Nm(i, j) = M(di, dof_[static_cast<std::size_t>(j)]);
        Nm(i, i) -= m->dof_armature[di];
      }
      model_->inertia_bias(*data, theta, q, qd, N, h);
      const double dn = (Nm - N).cwiseAbs().maxCoeff() / std::max(1e-300, N.norm());
      const double dh = (hm - h).cwiseAbs().maxCoeff() / (1.0 + h.norm());
      if (dn > 1e-8 || dh > 1e-8) {
        const bool inertia = dn / 1e-8 >= dh / 1e-8;
        Eigen::Index row = 0;
        if (inertia)
          (Nm - N).cwiseAbs().rowwise().maxCoeff().maxCoeff(&row);
        else
          (hm - h).cwiseAbs().maxCoeff(&row);
        std::ostringstream os;
        os.precision(3);
        os << options_.file << ": the MuJoCo model's " << (inertia ? "mass matrix N(q)" : "bias force h(q, qd)")
           << " differs from the model's at joint '" << model_->chain().joints[static_cast<std::size_t>(row)].name
           << "' by " << (inertia ? dn : dh) << " (relative) at " << (k == 0 ? "q = 0" : "a random state")
           << ": the file must describe the model's robot (same joint origins, axes and links; only damping, "
              "armature, friction loss and limits may be its own)";
        throw_usage(os.str());
      }
    }
  }

  std::shared_ptr<const RigidBodyModel> model_;
  MujocoPlantOptions options_;
  MjModelPtr proto_;
  std::vector<int> qpos_, dof_, actuator_;
  BodyMap bodies_;
  bool has_extras_ = false;
};

SimulationResult MujocoEngine::simulate(const TruePlant& plant, const Reference& ref, const Controller& ctrl,
                                        CVecRef q0, CVecRef qd0, const SimulationOptions& o, Observer& obs) const {
  const auto start = std::chrono::steady_clock::now();
  validate(o);
  const int n = plant.dof();
  const double h = step_of(o);
  const long steps = multiple(o.horizon, h);
  const long every_output = multiple(o.output_dt, h);
  const long every_control = o.control_rate > 0.0 ? multiple(1.0 / o.control_rate, h) : 1;
  const ParameterSchedule& schedule = plant.schedule();
  const bool varying = !schedule.is_constant();
  Vec theta = schedule.at(o.t0);
  MjModelPtr m = instantiate(theta);
  m->opt.timestep = h;
  MjDataPtr d(mjl().mj_makeData(m.get()));
  if (!d) throw Error(ErrorKind::kInternal, "MuJoCo: cannot allocate its data (out of memory)");
  mjl().mj_setConst(m.get(), d.get());

  SimulationResult res;
  res.engine = "mujoco";
  res.engine_description = describe();
  SimulationStats& st = res.stats;
  EngineRunStats& es = res.engine_stats;
  es.timestep = h;

  Vec q(n), qd(n), qr(n), qrd(n), qrdd(n), u(n), ua(n), prev(n), tau(n), F(n), applied(n);
  // The applied input is recorded where it may differ from the commanded
  // one: the plant's limits, or the file's actuator ranges (extras).
  const bool limited = plant.input_may_saturate() || limits_input();
  const bool rated = plant.has_rate_limits();
  const Eigen::PartialPivLU<Mat> R_lu(plant.R());
  auto cws = ctrl.make_workspace();
  const Mat& R = plant.R();
  const bool disturbed = !plant.disturbances().empty();
  for (int i = 0; i < n; ++i) {
    d->qpos[qpos_[static_cast<std::size_t>(i)]] = q0[i];
    d->qvel[dof_[static_cast<std::size_t>(i)]] = qd0[i];
  }
  d->time = o.t0;
  double next_progress = 0.0;
  const long before_bad = d->warning[mjWARN_BADQACC].number;

  auto fail = [&](RunStatus status, double t, const std::string& message) {
    res.status = status;
    res.t_end = t;
    res.message = message;
  };
  res.status = RunStatus::kOk;
  bool saturated_now = false;  // the held input saturates an actuator
  for (long k = 0;; ++k) {
    const double t = o.t0 + static_cast<double>(k) * h;
    for (int i = 0; i < n; ++i) {
      q[i] = d->qpos[qpos_[static_cast<std::size_t>(i)]];
      qd[i] = d->qvel[dof_[static_cast<std::size_t>(i)]];
    }
    if (d->warning[mjWARN_BADQACC].number > before_bad) {
      fail(RunStatus::kDiverged, t,
           "MuJoCo: its acceleration became NaN/Inf (a bad number in qacc) before t = " + std::to_string(t));
      break;
    }
    if (!q.allFinite() || !qd.allFinite() || q.cwiseAbs().maxCoeff() > o.state_bound ||
        qd.cwiseAbs().maxCoeff() > o.state_bound) {
      std::ostringstream os;
      os << "the state "
         << (q.allFinite() && qd.allFinite() ? "left the bound " + std::to_string(o.state_bound) : "became NaN/Inf")
         << " at t = " << t;
      fail(RunStatus::kDiverged, t, os.str());
      break;
    }
    if (o.cancel && o.cancel()) {
      fail(RunStatus::kInterrupted, t, "interrupted");
      break;
    }
    ref.eval(t, qr, qrd, qrdd);
    if (k < steps && k % every_control == 0) {
      ctrl.compute(t, q, qd, ReferenceSample{qr, qrd, qrdd}, *cws, u);
      ++st.controller_evaluations;
      plant.saturate(u, ua);
      if (rated) {  // from the previous sample's applied input (the first: clipped only)
        if (k > 0) plant.limit_rate(prev, static_cast<double>(every_control) * h, ua);
        prev = ua;
      }
      tau.noalias() = R * ua;
      if (disturbed) {
        F.setZero();
        for (const auto& dist : plant.disturbances()) dist->add(t, q, qd, F);
        tau -= F;
      }
      for (int j = 0; j < m->nv; ++j) d->qfrc_applied[j] = 0.0;
      bool saturated = false;
      for (int i = 0; i < n; ++i) {
        const int a = actuator_[static_cast<std::size_t>(i)];
        if (a < 0) {
          d->qfrc_applied[dof_[static_cast<std::size_t>(i)]] = tau[i];
          continue;
        }
        const double gain = m->actuator_gainprm[a * mjNGAIN], gear = m->actuator_gear[a * 6];
        const double c = tau[i] / (gain * gear);
        d->ctrl[a] = c;
        double ratio = 0.0;
        if (m->actuator_ctrllimited[a]) {
          const double lo = m->actuator_ctrlrange[2 * a], hi = m->actuator_ctrlrange[2 * a + 1];
          if (c < lo || c > hi) saturated = true;
          const double lim = c >= 0.0 ? hi : lo;
          if (lim != 0.0 && c / lim > 0.0) ratio = std::max(ratio, c / lim);
        }
        if (m->actuator_forcelimited[a]) {
          const double f = gain * std::clamp(c, m->actuator_ctrllimited[a] ? m->actuator_ctrlrange[2 * a] : c,
                                             m->actuator_ctrllimited[a] ? m->actuator_ctrlrange[2 * a + 1] : c);
          const double lo = m->actuator_forcerange[2 * a], hi = m->actuator_forcerange[2 * a + 1];
          if (f < lo || f > hi) saturated = true;
          const double lim = f >= 0.0 ? hi : lo;
          if (lim != 0.0 && gain * c / lim > 0.0) ratio = std::max(ratio, gain * c / lim);
        }
        es.max_demand_ratio = std::max(es.max_demand_ratio, ratio);
        double f = c;  // the force the actuator applies: ctrl and force clipped as MuJoCo does
        if (m->actuator_ctrllimited[a])
          f = std::clamp(f, m->actuator_ctrlrange[2 * a], m->actuator_ctrlrange[2 * a + 1]);
        f *= gain;
        if (m->actuator_forcelimited[a])
          f = std::clamp(f, m->actuator_forcerange[2 * a], m->actuator_forcerange[2 * a + 1]);
        tau[i] = f * gear;
      }
      if (limited) {  // the applied input: R u_a = the generalised force applied + F
        if (disturbed) tau += F;
        applied = R_lu.solve(tau);
      }
      if (!u.allFinite()) {
        fail(RunStatus::kDiverged, t, "the controller's input became NaN/Inf at t = " + std::to_string(t));
        break;
      }
      saturated_now = saturated;
    }
    if (k % every_output == 0 || k == steps) {
      obs.on_sample(
          Sample{t, view(q), view(qd), view(qr), view(qrd), view(qrdd), view(u), limited ? applied.data() : nullptr});
      ++st.output_samples;
    }
    if (k == steps) {
      res.t_end = t;
      break;
    }
    if (st.steps >= o.max_steps) {
      fail(RunStatus::kMaxSteps, t, "more than " + std::to_string(o.max_steps) + " integrator steps");
      break;
    }
    if (varying && k > 0) {
      schedule.eval(t, theta);
      apply(*m, theta);
    }
    d->time = t;
    mjl().mj_step(m.get(), d.get());
    ++st.steps;
    st.rhs_evaluations += m->opt.integrator == mjINT_RK4 ? 4 : 1;
    if (saturated_now) ++es.saturated_steps;
    for (int e = 0; e < d->nefc; ++e)
      if (d->efc_type[e] == mjCNSTR_LIMIT_JOINT) {
        ++es.limit_steps;
        break;
      }
    if (o.progress) {
      const double frac = static_cast<double>(k + 1) / static_cast<double>(steps);
      if (frac >= next_progress) {
        o.progress(frac);
        next_progress = frac + 0.01;
      }
    }
  }
  es.steps = st.steps;
  es.saturated_time_s = static_cast<double>(es.saturated_steps) * h;
  st.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace

bool mujoco_available() { return detail::try_mujoco_library(nullptr) != nullptr; }
std::string mujoco_version() {
  const detail::MujocoLibrary* lib = detail::try_mujoco_library(nullptr);
  return lib ? lib->mj_versionString() : "";
}

std::string mujoco_frames_unavailable() {
#if CONTRAIL_MUJOCO_RENDER
  return offscreen_unavailable_reason();
#else
  return "this build of contrail cannot render frames (EGL or lodepng was not found when it was configured: "
         "libegl-dev, liblodepng-dev)";
#endif
}

int write_mujoco_frames(const TruePlant& plant, const std::string& model_file, const TrajectoryRecorder& trajectory,
                        const std::string& dir, const FrameOptions& o) {
  const std::string why = mujoco_frames_unavailable();
  if (!why.empty()) throw_usage("--frames: " + why);
#if CONTRAIL_MUJOCO_RENDER
  if (!(o.fps > 0.0) || !std::isfinite(o.fps)) throw_usage("--fps: must be > 0");
  const Vec theta = plant.schedule().at(trajectory.rows() ? trajectory.at(0, 0) : 0.0);
  std::shared_ptr<const PlantEngine> own;
  const auto* engine = dynamic_cast<const MujocoEngine*>(plant.engine().get());
  if (!engine) {
    auto model = std::dynamic_pointer_cast<const RigidBodyModel>(plant.model_ptr());
    if (!model || model_file.empty()) throw_usage("--frames: needs a robot (model.type: urdf), which MuJoCo draws");
    MujocoPlantOptions mo;
    mo.file = model_file;
    own = make_mujoco_engine(model, theta, mo);
    engine = dynamic_cast<const MujocoEngine*>(own.get());
  }
  MjModelPtr m = engine->instantiate(theta);
  MjDataPtr d(mjl().mj_makeData(m.get()));
  OffscreenRenderer renderer(m.get(), o.width, o.height);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(ErrorKind::kIo, dir + ": cannot create the folder (" + ec.message() + ")");
  const int n = trajectory.dof();
  const double period = 1.0 / o.fps;
  double next = -std::numeric_limits<double>::infinity();
  int frames = 0;
  for (std::size_t row = 0; row < trajectory.rows(); ++row) {
    const double t = trajectory.at(row, 0);
    if (t < next - 1e-9 * period) continue;
    next = (std::isfinite(next) ? next : t) + period;
    for (int i = 0; i < n; ++i) d->qpos[engine->qpos()[static_cast<std::size_t>(i)]] = trajectory.at(row, 1 + i);
    mjl().mj_forward(m.get(), d.get());
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%05d.png", frames);
    renderer.write_png(d.get(), dir + name);
    ++frames;
  }
  return frames;
#else
  (void)plant, (void)model_file, (void)trajectory, (void)dir, (void)o;
  return 0;
#endif
}

std::shared_ptr<const PlantEngine> make_mujoco_engine(std::shared_ptr<const RigidBodyModel> model, CVecRef theta,
                                                      const MujocoPlantOptions& options) {
  if (!model) throw_usage("plant.engine: mujoco needs a robot model (model.type: urdf)");
  return std::make_shared<MujocoEngine>(std::move(model), theta, options);
}

}  // namespace contrail

#else  // no MuJoCo in this build

namespace contrail {

bool mujoco_available() { return false; }
std::string mujoco_version() { return ""; }
std::string mujoco_frames_unavailable() {
  return "this build of contrail has no MuJoCo (libmujoco-dev was not found when it was configured)";
}
int write_mujoco_frames(const TruePlant&, const std::string&, const TrajectoryRecorder&, const std::string&,
                        const FrameOptions&) {
  throw_usage("--frames: " + mujoco_frames_unavailable());
}

std::shared_ptr<const PlantEngine> make_mujoco_engine(std::shared_ptr<const RigidBodyModel>, CVecRef,
                                                      const MujocoPlantOptions&) {
  throw_usage(
      "plant.engine: this build of contrail has no MuJoCo (libmujoco-dev was not found when it was configured; "
      "scripts/install-deps.sh installs it)");
}

}  // namespace contrail

#endif
