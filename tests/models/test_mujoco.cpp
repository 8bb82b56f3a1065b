// A second independent check of the rigid-body algorithms: MuJoCo (Debian's
// libmujoco-dev, 2.2.2) reads the same URDF with its own importer (mj_loadXML)
// and computes the joint-space inertia (mj_crb, expanded by mj_fullM) and the
// bias force qfrc_bias = C(q, qd) qd + G(q) (mj_rne) on 50 random states of
// every robot in robots/. The joints are matched by name, not by position: a
// joint missing on either side is a failure that names it.
//
// Conventions: URDF has no gravity; contrail's loader and MuJoCo both default
// to (0, 0, -9.81) in the root frame, which MuJoCo welds to the world at the
// origin (checked below, not assumed). MuJoCo's armature enters qM; URDF has
// none and the importer sets none (checked to be 0). Damping, friction loss
// and joint stiffness are passive forces (qfrc_passive), not part of qM or
// qfrc_bias; they are set to 0 all the same. The files carry no geometry, so
// every inertia is the file's own (no inertia from geoms, no contacts). Each
// file gets <mujoco><compiler fusestatic="false"/></mujoco>: MuJoCo then keeps
// every link behind a fixed joint (iiwa_link_ee, link_10_fixed, tip, ...) as a
// body of its own, so contrail's merging is checked against a tree that merges
// nothing.
//
// MuJoCo's one approximation: the importer turns each full inertia tensor into
// principal moments and a rotation with mju_eig3, a Jacobi iteration that stops
// when the next rotation's cosine exceeds 1 - 1e-12, i.e. at angles below
// sqrt(2e-12) = 1.4e-6 rad. The off-diagonal entry it then drops is up to
// 1.4e-6 of the tensor's principal spread: 2.5e-8 kg m^2 for iiwa_link_2, an
// error of 1e-8 relative in N. No compiler option of MuJoCo 2.2.2 changes
// this, and fusestatic (MuJoCo's URDF default) would apply it again to every
// merged body. Hence two inputs:
//   - ROBOT: each tensor with products is given to MuJoCo in its principal
//     axes (diagonalised here in double precision, the rotation folded into
//     the inertial rpy), which mju_eig3 returns to rounding. Tolerance 1e-9,
//     relative to |N| (Frobenius) and to 1 + |h|: both sides agree to rounding
//     (~1e-15 relative), while a modelling difference (a wrong frame, a lost
//     term, a misplaced fixed link) is 1e-3 relative or more.
//   - ROBOT_as_written: the file's own tensors. The tolerance adds the bound
//     derived from mju_eig3's own result on each tensor (E = the sum over all
//     the file's tensors of |dI|_2, MuJoCo's minus the file's): N and h are
//     linear in each body's rotational inertia, a revolute axis is a unit
//     vector and a prismatic one has no angular part, so |dN_ij| <= E; with
//     qdd = 0 a body's angular acceleration is at most W^2 and its angular
//     velocity at most W (W = the sum of |qd| over the revolute joints), so
//     |dh_i| <= 2 W^2 E.

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <memory>
#include <ostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "contrail/io/urdf.hpp"
#include "support/robots.hpp"

namespace contrail {
namespace {

namespace fs = std::filesystem;

using testing::shipped_robots;

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << path << ": cannot read";
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// --- the URDF text as MuJoCo gets it ------------------------------------------

/// The value of attribute `name` in the element text `element` ("<origin .../>"),
/// or `fallback` when it has none.
std::string attribute(const std::string& element, const std::string& name, const std::string& fallback) {
  const std::string key = " " + name + "=\"";
  const auto at = element.find(key);
  if (at == std::string::npos) return fallback;
  const auto begin = at + key.size();
  return element.substr(begin, element.find('"', begin) - begin);
}

/// The element `<tag .../>` inside `block` (empty when there is none).
std::string element(const std::string& block, const std::string& tag) {
  const auto begin = block.find("<" + tag + " ");
  if (begin == std::string::npos) return "";
  return block.substr(begin, block.find("/>", begin) + 2 - begin);
}

Eigen::Vector3d numbers(const std::string& text) {
  std::istringstream in(text);
  Eigen::Vector3d v;
  in >> v[0] >> v[1] >> v[2];
  EXPECT_FALSE(in.fail()) << "not three numbers: '" << text << "'";
  return v;
}

/// URDF's rpy: R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Matrix3d rotation_of_rpy(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

/// The rpy of a rotation with |R(2, 0)| < 1 (pitch in (-pi/2, pi/2)).
Eigen::Vector3d rpy_of_rotation(const Eigen::Matrix3d& R) {
  return {std::atan2(R(2, 1), R(2, 2)), std::atan2(-R(2, 0), std::hypot(R(2, 1), R(2, 2))),
          std::atan2(R(1, 0), R(0, 0))};
}

/// The inertia tensor of an <inertia .../> element.
Eigen::Matrix3d tensor_of(const std::string& inertia) {
  const auto get = [&](const char* name) { return std::stod(attribute(inertia, name, "0")); };
  Eigen::Matrix3d I;
  I << get("ixx"), get("ixy"), get("ixz"), get("ixy"), get("iyy"), get("iyz"), get("ixz"), get("iyz"), get("izz");
  return I;
}

std::string number_text(double x) {
  std::ostringstream out;
  out.precision(17);
  out << x;
  return out.str();
}

/// Every <inertial> block of `xml`, in order.
std::vector<std::string> inertial_blocks(const std::string& xml) {
  std::vector<std::string> blocks;
  for (auto at = xml.find("<inertial>"); at != std::string::npos; at = xml.find("<inertial>", at + 1))
    blocks.push_back(xml.substr(at, xml.find("</inertial>", at) - at));
  return blocks;
}

/// `xml` with each inertia tensor that has products of inertia written in its
/// principal axes: I = R diag(l) R' in the inertial frame F (rpy) becomes
/// diag(l) in the frame F R, whose rpy is written instead. Of the 24 proper
/// orderings of the axes, the one furthest from pitch = +-pi/2 is taken, so
/// that the rpy is well conditioned (|R(2, 0)| <= 1/sqrt(3)).
std::string in_principal_axes(const std::string& xml) {
  std::string out;
  std::size_t from = 0;
  for (auto at = xml.find("<inertial>"); at != std::string::npos; at = xml.find("<inertial>", from)) {
    const auto end = xml.find("</inertial>", at);
    const std::string block = xml.substr(at, end - at), origin = element(block, "origin");
    const std::string inertia = element(block, "inertia"), mass = element(block, "mass");
    EXPECT_FALSE(inertia.empty() || mass.empty()) << "an <inertial> without <mass> or <inertia>: " << block;
    const Eigen::Matrix3d I = tensor_of(inertia);
    out += xml.substr(from, at - from);
    from = end;
    if (I(0, 1) == 0.0 && I(0, 2) == 0.0 && I(1, 2) == 0.0) {  // diagonal already: as written
      out += block;
      continue;
    }
    const Eigen::Matrix3d F = rotation_of_rpy(numbers(attribute(origin, "rpy", "0 0 0")));
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
    Eigen::Matrix3d best = Eigen::Matrix3d::Identity();
    Eigen::Vector3d moments = Eigen::Vector3d::Zero();
    double best_r20 = 2.0;
    const std::array<std::array<int, 3>, 6> orders = {
        {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
    for (const auto& order : orders)
      for (int signs = 0; signs < 4; ++signs) {
        Eigen::Matrix3d V;
        for (int k = 0; k < 3; ++k) V.col(k) = eig.eigenvectors().col(order[static_cast<std::size_t>(k)]);
        if (signs & 1) V.col(0) = -V.col(0);
        if (signs & 2) V.col(1) = -V.col(1);
        if (V.determinant() < 0) V.col(2) = -V.col(2);
        const Eigen::Matrix3d R = F * V;
        if (std::abs(R(2, 0)) < best_r20) {
          best_r20 = std::abs(R(2, 0)), best = R;
          for (int k = 0; k < 3; ++k) moments[k] = eig.eigenvalues()[order[static_cast<std::size_t>(k)]];
        }
      }
    // The rewrite keeps the tensor (in the link frame) to rounding.
    const Eigen::Matrix3d again = rotation_of_rpy(rpy_of_rotation(best));
    EXPECT_LT((again * moments.asDiagonal() * again.transpose() - F * I * F.transpose()).norm(), 1e-14 * I.norm())
        << block;
    const Eigen::Vector3d rpy = rpy_of_rotation(best);
    out += "<inertial>\n      <origin xyz=\"" + attribute(origin, "xyz", "0 0 0") + "\" rpy=\"" + number_text(rpy[0]) +
           " " + number_text(rpy[1]) + " " + number_text(rpy[2]) + "\"/>\n      " + mass + "\n      <inertia ixx=\"" +
           number_text(moments[0]) + "\" ixy=\"0\" ixz=\"0\" iyy=\"" + number_text(moments[1]) + "\" iyz=\"0\" izz=\"" +
           number_text(moments[2]) + "\"/>\n    ";
  }
  return out + xml.substr(from);
}

/// `xml` with a <mujoco><compiler .../></mujoco> extension element (MuJoCo's
/// URDF importer reads it; urdfdom ignores it) as the robot's first child.
std::string with_compiler_options(const std::string& xml, const std::string& attributes) {
  const auto robot = xml.find("<robot");
  const auto end = robot == std::string::npos ? robot : xml.find('>', robot);
  EXPECT_NE(end, std::string::npos) << "no <robot> element";
  if (end == std::string::npos) return xml;
  return xml.substr(0, end + 1) + "<mujoco><compiler " + attributes + "/></mujoco>" + xml.substr(end + 1);
}

/// E: the sum over the file's inertia tensors of |dI|_2, MuJoCo's principal
/// decomposition (mju_eig3, as its importer computes it) minus the tensor.
double eig3_error_bound(const std::string& xml) {
  double sum = 0.0;
  for (const auto& block : inertial_blocks(xml)) {
    const Eigen::Matrix3d I = tensor_of(element(block, "inertia"));
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> full = I, vectors;
    Eigen::Vector3d values;
    std::array<mjtNum, 4> quat{};
    mju_eig3(values.data(), vectors.data(), quat.data(), full.data());
    const Eigen::Matrix3d dI = vectors * values.asDiagonal() * vectors.transpose() - I;
    sum += Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(dI).eigenvalues().cwiseAbs().maxCoeff();
  }
  return sum;
}

// --- MuJoCo --------------------------------------------------------------------

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, DataDeleter>;

/// MuJoCo's model of the URDF text `xml`, compiled from memory (MuJoCo's
/// virtual file system) under the name `name`; null with MuJoCo's message in
/// `error` when it does not compile.
MjModelPtr mujoco_from_text(const std::string& xml, const std::string& name, std::string& error) {
  auto vfs = std::make_unique<mjVFS>();  // ~2 MB of file names: not on the stack
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), name.c_str(), static_cast<int>(xml.size())) != 0) {
    error = "cannot create " + name + " in MuJoCo's virtual file system";
    return nullptr;
  }
  const int file = mj_findFileVFS(vfs.get(), name.c_str());
  std::memcpy(vfs->filedata[file], xml.data(), xml.size());
  char message[1000] = "";
  MjModelPtr model(mj_loadXML(name.c_str(), vfs.get(), message, sizeof message));
  mj_deleteVFS(vfs.get());
  error = message;
  return model;
}

std::string mujoco_joint_name(const mjModel& m, int id) {
  const char* name = mj_id2name(&m, mjOBJ_JOINT, id);
  return name ? name : "(unnamed joint " + std::to_string(id) + ")";
}

/// MuJoCo's addresses of contrail's coordinates, matched by joint name.
struct JointMap {
  std::vector<int> qpos, dof;  ///< for contrail's coordinate i
  std::string problems;        ///< empty: every joint matched one to one
};

JointMap map_joints(const mjModel& m, const RigidBodyChain& chain) {
  JointMap map;
  std::ostringstream problems;
  std::vector<bool> matched(static_cast<std::size_t>(m.njnt), false);
  for (const auto& joint : chain.joints) {
    const int id = mj_name2id(&m, mjOBJ_JOINT, joint.name.c_str());
    if (id < 0) {
      problems << "contrail's joint '" << joint.name << "' is not a joint of MuJoCo's model; ";
      continue;
    }
    matched[static_cast<std::size_t>(id)] = true;
    const bool prismatic = joint.type == RigidBodyJoint::Type::kPrismatic;
    if (m.jnt_type[id] != (prismatic ? mjJNT_SLIDE : mjJNT_HINGE))
      problems << "joint '" << joint.name << "' is " << (prismatic ? "prismatic" : "revolute")
               << " in contrail but of mjtJoint type " << m.jnt_type[id] << " in MuJoCo; ";
    map.qpos.push_back(m.jnt_qposadr[id]);
    map.dof.push_back(m.jnt_dofadr[id]);
  }
  for (int id = 0; id < m.njnt; ++id)
    if (!matched[static_cast<std::size_t>(id)])
      problems << "MuJoCo's joint '" << mujoco_joint_name(m, id) << "' is not a coordinate of contrail's model; ";
  if (m.nv != static_cast<int>(chain.joints.size()))
    problems << "MuJoCo has " << m.nv << " degrees of freedom, contrail " << chain.joints.size() << "; ";
  map.problems = problems.str();
  return map;
}

/// The mass on moving bodies: MuJoCo's bodies not welded to the world.
double mujoco_moving_mass(const mjModel& m) {
  double mass = 0.0;
  for (int b = 1; b < m.nbody; ++b)
    if (m.body_weldid[b] != 0) mass += m.body_mass[b];
  return mass;
}

// --- the comparison --------------------------------------------------------------

struct Case {
  std::string file;
  bool as_written = false;  ///< the file's tensors (false: in principal axes)
};

std::string case_name(const Case& c) { return fs::path(c.file).stem().string() + (c.as_written ? "_as_written" : ""); }

void PrintTo(const Case& c, std::ostream* out) { *out << case_name(c); }

std::vector<Case> cases() {
  std::vector<Case> all;
  for (const auto& file : shipped_robots()) {
    all.push_back({file, false});
    all.push_back({file, true});
  }
  return all;
}

class UrdfAgainstMujoco : public ::testing::TestWithParam<Case> {};

TEST_P(UrdfAgainstMujoco, MassMatrixAndBiasForceAgreeOnRandomStates) {
  const Case& c = GetParam();
  const std::string robot = case_name(c);
  const auto model = load_urdf_model(c.file);
  const RigidBodyChain& chain = model->chain();
  const std::string text = read_text(c.file);
  const std::string input =
      with_compiler_options(c.as_written ? text : in_principal_axes(text), "fusestatic=\"false\"");
  // The part of the tolerance that MuJoCo's diagonalisation needs (file comment).
  const double E = c.as_written ? eig3_error_bound(text) : 0.0;
  std::string error;
  const MjModelPtr m = mujoco_from_text(input, fs::path(c.file).filename().string(), error);
  ASSERT_TRUE(m) << robot << ": MuJoCo cannot load " << c.file << ": " << error;
  EXPECT_TRUE(error.empty()) << robot << ": MuJoCo warns: " << error;

  const JointMap map = map_joints(*m, chain);
  ASSERT_TRUE(map.problems.empty()) << robot << ": the joints do not match by name: " << map.problems;
  const int n = model->dof();

  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(m->opt.gravity[k], chain.gravity[k]) << robot << ": gravity component " << k << " differs";
  for (int i = 0; i < n; ++i) {
    const int dof = map.dof[static_cast<std::size_t>(i)];
    EXPECT_EQ(m->dof_armature[dof], 0.0) << robot << ": MuJoCo gave joint '" << chain.joints[i].name << "' armature";
    m->dof_armature[dof] = 0.0;  // enters qM
    m->dof_damping[dof] = 0.0;   // passive forces: not in qM or qfrc_bias
    m->dof_frictionloss[dof] = 0.0;
  }
  for (int j = 0; j < m->njnt; ++j) m->jnt_stiffness[j] = 0.0;

  double contrail_mass = chain.has_payload ? chain.payload.mass : 0.0;
  for (const auto& link : chain.links) contrail_mass += link.mass;
  EXPECT_NEAR(mujoco_moving_mass(*m), contrail_mass, 1e-12 * contrail_mass) << robot << ": moving mass";

  const MjDataPtr d(mj_makeData(m.get()));
  ASSERT_TRUE(d) << robot;
  const Vec theta = model->nominal_parameters();
  const auto data = model->make_data();
  std::mt19937 rng(20261215u);
  std::uniform_real_distribution<double> unit(0.0, 1.0), vel(-2.0, 2.0);
  Vec q(n), qd(n), h(n), hm(n);
  Mat N(n, n), Nm(n, n);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> dense(m->nv, m->nv);
  const auto name = [&](Eigen::Index i) { return chain.joints[static_cast<std::size_t>(i)].name; };
  double worst_N = 0.0, worst_h = 0.0, used = 0.0;  // used: the largest difference / tolerance
  for (int s = 0; s < 50; ++s) {
    // q within the joint's limits (angles of continuous joints in [-pi, pi]), qd in [-2, 2].
    double W = 0.0;  // the sum of |qd| over the revolute joints
    for (int i = 0; i < n; ++i) {
      const RigidBodyJoint& joint = chain.joints[static_cast<std::size_t>(i)];
      const bool limited = joint.has_limits && std::isfinite(joint.lower) && std::isfinite(joint.upper);
      const double lo = limited ? joint.lower : -M_PI, hi = limited ? joint.upper : M_PI;
      q[i] = lo + (hi - lo) * unit(rng);
      qd[i] = vel(rng);
      if (joint.type == RigidBodyJoint::Type::kRevolute) W += std::abs(qd[i]);
    }
    mj_resetData(m.get(), d.get());
    for (int i = 0; i < n; ++i) {
      d->qpos[map.qpos[static_cast<std::size_t>(i)]] = q[i];
      d->qvel[map.dof[static_cast<std::size_t>(i)]] = qd[i];
    }
    mj_forward(m.get(), d.get());
    mj_fullM(m.get(), dense.data(), d->qM);
    for (int i = 0; i < n; ++i) {
      const int di = map.dof[static_cast<std::size_t>(i)];
      hm[i] = d->qfrc_bias[di];
      for (int j = 0; j < n; ++j) Nm(i, j) = dense(di, map.dof[static_cast<std::size_t>(j)]);
    }
    model->inertia_bias(*data, theta, q, qd, N, h);

    std::ostringstream state;
    state.precision(17);
    state << " at q = [" << q.transpose() << "], qd = [" << qd.transpose() << "]";
    Eigen::Index r = 0, col = 0;
    const double sN = N.norm(), dN = (N - Nm).cwiseAbs().maxCoeff(&r, &col), tN = 1e-9 * sN + E;
    worst_N = std::max(worst_N, dN / sN), used = std::max(used, dN / tN);
    EXPECT_LE(dN, tN) << std::setprecision(17) << robot << ": N(" << name(r) << ", " << name(col) << ") = " << N(r, col)
                      << " (contrail) vs " << Nm(r, col) << " (MuJoCo), difference " << dN << " > tolerance " << tN
                      << " (|N| = " << sN << ")" << state.str();
    const double sh = 1.0 + h.norm(), dh = (h - hm).cwiseAbs().maxCoeff(&r), th = 1e-9 * sh + 2.0 * W * W * E;
    worst_h = std::max(worst_h, dh / sh), used = std::max(used, dh / th);
    EXPECT_LE(dh, th) << std::setprecision(17) << robot << ": h(" << name(r) << ") = " << h[r] << " (contrail) vs "
                      << hm[r] << " (MuJoCo qfrc_bias), difference " << dh << " > tolerance " << th
                      << " (1 + |h| = " << sh << ")" << state.str();
  }
  std::printf(
      "[ mujoco   ] %-24s n = %2d: max |dN| / |N| = %.3g, max |dh| / (1 + |h|) = %.3g, E = %.3g, %.2g of the "
      "tolerance\n",
      robot.c_str(), n, worst_N, worst_h, E, used);
  RecordProperty("max_relative_difference_N", number_text(worst_N));
  RecordProperty("max_relative_difference_h", number_text(worst_h));
}

INSTANTIATE_TEST_SUITE_P(Robots, UrdfAgainstMujoco, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& info) { return case_name(info.param); });

TEST(UrdfAgainstMujoco, EveryShippedRobotIsChecked) {
  // The four robots of robots/README.md; a new robot joins the check by its file alone.
  EXPECT_GE(shipped_robots().size(), 4u);
}

TEST(UrdfAgainstMujoco, AJointMissingByNameIsAFailureThatNamesIt) {
  // ur5 with its elbow joint renamed on MuJoCo's side only: the match must name
  // both the joint MuJoCo lacks and the one contrail lacks.
  const std::string file = (fs::path(CONTRAIL_SOURCE_DIR) / "robots" / "ur5.urdf").string();
  const auto model = load_urdf_model(file);
  std::string text = read_text(file);
  const std::string from = "joint name=\"elbow_joint\"";
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, from.size(), "joint name=\"elbow_joint_renamed\"");
  std::string error;
  const MjModelPtr m = mujoco_from_text(text, "ur5_renamed.urdf", error);
  ASSERT_TRUE(m) << error;
  const JointMap map = map_joints(*m, model->chain());
  EXPECT_NE(map.problems.find("contrail's joint 'elbow_joint' is not a joint of MuJoCo's model"), std::string::npos)
      << map.problems;
  EXPECT_NE(map.problems.find("MuJoCo's joint 'elbow_joint_renamed' is not a coordinate of contrail's model"),
            std::string::npos)
      << map.problems;
  // The original file matches one to one, in order.
  const MjModelPtr original = mujoco_from_text(read_text(file), "ur5.urdf", error);
  ASSERT_TRUE(original) << error;
  const JointMap good = map_joints(*original, model->chain());
  EXPECT_EQ(good.problems, "");
  EXPECT_EQ(good.dof, (std::vector<int>{0, 1, 2, 3, 4, 5}));
}

TEST(UrdfAgainstMujoco, PrincipalAxesLeaveMujocoNothingToDiagonalise) {
  // The rewrite that the tight check relies on: mju_eig3 returns every
  // rewritten tensor to rounding (E ~ 1e-17 kg m^2; its reordering of the
  // moments turns the frame by exactly pi/2 up to rounding), while the file's
  // own tensors lose up to 2.5e-8 kg m^2 (iiwa_link_2) in its diagonalisation.
  const std::string file = (fs::path(CONTRAIL_SOURCE_DIR) / "robots" / "iiwa14.urdf").string();
  const std::string text = read_text(file);
  EXPECT_GT(eig3_error_bound(text), 1e-9);
  EXPECT_LT(eig3_error_bound(in_principal_axes(text)), 1e-15);
  EXPECT_EQ(inertial_blocks(in_principal_axes(text)).size(), inertial_blocks(text).size());
}

}  // namespace
}  // namespace contrail
