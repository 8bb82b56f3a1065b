#include "contrail/io/urdf.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <utility>

#include "contrail/core/error.hpp"
#include "core/shared_library.hpp"
#include "io/urdf_parser.hpp"

namespace contrail {

namespace {

/// The URDF parser module's entry point, loaded on the first call (thread-safe).
detail::UrdfParseFunction urdf_parser() {
  static constexpr detail::ModuleSpec kParser{
      "URDF parser",           "CONTRAIL_URDF_PARSER",         CONTRAIL_URDF_PARSER_FILE,
      CONTRAIL_INSTALL_LIBDIR, CONTRAIL_URDF_PARSER_INSTALLED, CONTRAIL_URDF_PARSER_BUILT,
      "contrail_urdf_parse"};
  static const auto loaded = [] {
    std::pair<detail::UrdfParseFunction, std::string> r{nullptr, {}};
    r.first = reinterpret_cast<detail::UrdfParseFunction>(detail::module_entry_point(kParser, false, &r.second));
    return r;
  }();
  if (loaded.first == nullptr) throw Error(ErrorKind::kInternal, loaded.second);
  return loaded.first;
}

/// The line of each <joint> and <link> element (for located messages), and
/// the structural checks urdfdom reports without a location.
struct Lines {
  std::map<std::string, int> joint, link;
};

struct Pose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Pose operator*(const Pose& o) const { return {R * o.R, p + R * o.p}; }
};

Pose pose_of(const urdf::Pose& u) {
  Pose t;
  t.p = Eigen::Vector3d(u.position.x, u.position.y, u.position.z);
  Eigen::Quaterniond qn(u.rotation.w, u.rotation.x, u.rotation.y, u.rotation.z);
  t.R = qn.normalized().toRotationMatrix();
  return t;
}

class Reader {
 public:
  Reader(std::string source, const UrdfOptions& options) : source_(std::move(source)), options_(options) {}

  RigidBodyChain read(const std::string& xml) {
    detail::UrdfParse parsed;
    urdf_parser()(xml, parsed);
    prescan(parsed);
    const urdf::ModelInterfaceSharedPtr& model = parsed.model;
    const std::string& message = parsed.message;
    if (!model) fail(0, "not a valid URDF" + (message.empty() ? std::string() : ": " + message));
    chain_.robot = model->getName();
    chain_.source = source_;
    chain_.gravity = options_.gravity;
    const auto root = model->getRoot();
    if (!root) fail(0, "the URDF has no root link");
    chain_.base_link = root->name;
    walk(*root, -1, Pose{});
    if (chain_.joints.empty())
      fail(0, "the robot has no moving joint (expected a revolute, continuous or prismatic joint)");
    if (options_.payload) {
      RigidBodyPayload p = *options_.payload;
      const auto it = where_.find(p.link);
      if (it == where_.end()) fail(0, "payload.link: the robot has no link '" + p.link + "'");
      if (it->second.first < 0)
        fail(line_of_link(p.link),
             "payload.link: link '" + p.link + "' is fixed to the world (expected a moving link)");
      p.body = it->second.first;
      p.rotation = it->second.second.R;
      p.translation = it->second.second.p;
      chain_.has_payload = true;
      chain_.payload = p;
    }
    return std::move(chain_);
  }

 private:
  [[noreturn]] void fail(int line, const std::string& what) const {
    std::string m = source_;  // appended, not a + chain (GCC 12 -Wrestrict)
    if (line > 0) m.append(":").append(std::to_string(line));
    throw_usage(m.append(": ").append(what));
  }
  int line_of_joint(const std::string& name) const {
    const auto it = lines_.joint.find(name);
    return it == lines_.joint.end() ? 0 : it->second;
  }
  int line_of_link(const std::string& name) const {
    const auto it = lines_.link.find(name);
    return it == lines_.link.end() ? 0 : it->second;
  }
  [[noreturn]] void fail_joint(const std::string& joint, const std::string& what) const {
    fail(line_of_joint(joint), "joint '" + joint + "': " + what);
  }

  /// Line numbers, and the closed-loop check (urdfdom reports it without
  /// naming the joint's place).
  void prescan(const detail::UrdfParse& p) {
    if (!p.xml_error.empty()) fail(p.xml_error_line, "XML error: " + p.xml_error);
    if (!p.robot) fail(0, "not a URDF (expected a <robot> element)");
    std::map<std::string, std::string> parent_of;  // child link -> joint
    for (const detail::UrdfElement& e : p.elements) {
      if (!e.joint) {
        lines_.link.emplace(e.name, e.line);
        continue;
      }
      lines_.joint.emplace(e.name, e.line);
      if (!e.has_child) continue;
      const auto [it, inserted] = parent_of.emplace(e.child, e.name);
      if (!inserted)
        fail(e.line, "joint '" + e.name + "': link '" + e.child + "' already has the parent joint '" + it->second +
                         "' (a closed loop; contrail models serial chains)");
      if (e.mimic)
        fail(e.line, "joint '" + e.name +
                         "': mimic joints are not supported (every moving joint is an independent coordinate)");
    }
  }

  /// Adds `link` (on body `body`, at `at` in that body's frame) and what hangs from it.
  void walk(const urdf::Link& link, int body, const Pose& at) {
    where_[link.name] = {body, at};
    if (link.inertial && link.inertial->mass != 0.0) {
      const auto& in = *link.inertial;
      if (body < 0) {
        chain_.fixed_links.push_back(link.name);
      } else {
        if (!(in.mass > 0.0))
          fail(line_of_link(link.name),
               "link '" + link.name + "': mass must be > 0 (got " + std::to_string(in.mass) + ")");
        RigidBodyInertial r;
        r.link = link.name;
        r.mass = in.mass;
        const Pose o = pose_of(in.origin);
        r.com = o.p;
        r.frame = o.R;
        r.inertia << in.ixx, in.ixy, in.ixz, in.iyy, in.iyz, in.izz;
        const Eigen::Vector3d ev = [&] {
          Eigen::Matrix3d I;
          I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
          return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues().eval();
        }();
        const double tol = 1e-9 * std::max(1.0, ev.cwiseAbs().maxCoeff());
        if (ev.minCoeff() < -tol)
          fail(line_of_link(link.name), "link '" + link.name + "': its inertia tensor is not positive semidefinite");
        if (ev[0] + ev[1] < ev[2] - tol)
          fail(line_of_link(link.name), "link '" + link.name +
                                            "': its inertia tensor violates the triangle inequality (principal "
                                            "moments a + b >= c), so no mass distribution has it");
        r.body = body;
        r.rotation = at.R;
        r.translation = at.p;
        chain_.links.push_back(std::move(r));
      }
    } else if (body < 0) {
      chain_.fixed_links.push_back(link.name);
    }
    // In file order (urdfdom lists them by name), so that a message about a
    // branch names the later joint.
    std::vector<urdf::JointSharedPtr> joints = link.child_joints;
    std::stable_sort(joints.begin(), joints.end(),
                     [&](const auto& a, const auto& b) { return line_of_joint(a->name) < line_of_joint(b->name); });
    for (const auto& jp : joints) {
      const urdf::Joint& j = *jp;
      const auto child = std::find_if(link.child_links.begin(), link.child_links.end(),
                                      [&](const auto& l) { return l->name == j.child_link_name; });
      if (child == link.child_links.end()) fail_joint(j.name, "its child link '" + j.child_link_name + "' is missing");
      const Pose origin = at * pose_of(j.parent_to_joint_origin_transform);
      if (j.type == urdf::Joint::FIXED) {
        walk(**child, body, origin);
        continue;
      }
      if (j.type == urdf::Joint::FLOATING || j.type == urdf::Joint::PLANAR || j.type == urdf::Joint::UNKNOWN)
        fail_joint(j.name, std::string("is ") +
                               (j.type == urdf::Joint::FLOATING ? "floating"
                                : j.type == urdf::Joint::PLANAR ? "planar"
                                                                : "of an unknown type") +
                               " (expected revolute, continuous, prismatic or fixed)");
      if (moving_from_body_.count(body))
        fail_joint(j.name, "the robot branches: joint '" + moving_from_body_[body] +
                               "' already continues the chain from the same rigid body (contrail models serial "
                               "chains; only fixed joints may branch)");
      moving_from_body_[body] = j.name;
      RigidBodyJoint r;
      r.name = j.name;
      r.child_link = j.child_link_name;
      r.type = j.type == urdf::Joint::PRISMATIC ? RigidBodyJoint::Type::kPrismatic : RigidBodyJoint::Type::kRevolute;
      r.continuous = j.type == urdf::Joint::CONTINUOUS;
      r.rotation = origin.R;
      r.translation = origin.p;
      r.axis = Eigen::Vector3d(j.axis.x, j.axis.y, j.axis.z);
      if (!(r.axis.norm() > 0.0)) fail_joint(j.name, "its axis is zero (expected a nonzero direction)");
      if (j.limits) {
        r.has_limits = true;
        r.lower = j.limits->lower;
        r.upper = j.limits->upper;
        r.effort = j.limits->effort;
        r.velocity = j.limits->velocity;
      }
      const int next = static_cast<int>(chain_.joints.size());
      chain_.joints.push_back(std::move(r));
      walk(**child, next, Pose{});
    }
  }

  std::string source_;
  UrdfOptions options_;
  Lines lines_;
  RigidBodyChain chain_;
  std::map<std::string, std::pair<int, Pose>> where_;
  std::map<int, std::string> moving_from_body_;
};

}  // namespace

RigidBodyChain parse_urdf(const std::string& xml, const std::string& source, const UrdfOptions& options) {
  return Reader(source, options).read(xml);
}

RigidBodyChain read_urdf(const std::string& path, const UrdfOptions& options) {
  // A regular file of a sane size: not a device or a pipe that never ends.
  constexpr std::uintmax_t kMaxBytes = 256u << 20;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw_usage(path + ": cannot read the URDF file (no such file)");
  if (std::filesystem::file_size(path, ec) > kMaxBytes)
    throw_usage(path + ": the URDF file is larger than 256 MiB (expected a robot description)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_usage(path + ": cannot read the URDF file");
  const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_urdf(xml, path, options);
}

std::shared_ptr<const RigidBodyModel> load_urdf_model(const std::string& path, const UrdfOptions& options) {
  return std::make_shared<const RigidBodyModel>(read_urdf(path, options));
}

}  // namespace contrail
