// An independent check of the rigid-body algorithms: Orocos KDL, reading the
// same URDF with its own parser (kdl_parser), computes N(q) (JntToMass),
// C(q, qd) qd (JntToCoriolis) and G(q) (JntToGravity) on 100 random states
// of every robot in robots/. contrail must agree to 1e-10, relative to the
// size of the quantity (KDL and contrail order their sums differently, so
// they agree to rounding, ~1e-15 relative; 1e-10 leaves room for the
// conditioning of the 30-joint chain while any modelling difference, a
// wrong frame or a lost term, is O(1e-3) or more).

#include <gtest/gtest.h>

#include <filesystem>
#include <kdl/chaindynparam.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <random>
#include <string>

#include "contrail/io/urdf.hpp"
#include "contrail/models/plant.hpp"
#include "support/robots.hpp"

namespace contrail {
namespace {

namespace fs = std::filesystem;

using testing::shipped_robots;

/// The KDL chain from the root to the deepest link of a serial URDF.
KDL::Chain kdl_chain(const std::string& file) {
  KDL::Tree tree;
  EXPECT_TRUE(kdl_parser::treeFromFile(file, tree)) << file;
  std::string tip = tree.getRootSegment()->first;
  int depth = 0;
  for (const auto& [name, element] : tree.getSegments()) {
    int d = 0;
    for (auto it = tree.getSegment(name); it != tree.getRootSegment(); it = GetTreeElementParent(it->second)) ++d;
    if (d > depth) depth = d, tip = name;
  }
  KDL::Chain chain;
  EXPECT_TRUE(tree.getChain(tree.getRootSegment()->first, tip, chain)) << file;
  return chain;
}

class UrdfAgainstKdl : public ::testing::TestWithParam<std::string> {};

TEST_P(UrdfAgainstKdl, MassCoriolisAndGravityAgreeOnRandomStates) {
  const std::string file = GetParam();
  const auto model = load_urdf_model(file);
  const KDL::Chain chain = kdl_chain(file);
  const int n = model->dof();
  ASSERT_EQ(static_cast<int>(chain.getNrOfJoints()), n) << file;
  KDL::ChainDynParam dyn(chain, KDL::Vector(0.0, 0.0, -9.81));
  const Vec theta = model->nominal_parameters();
  const auto data = model->make_data();
  std::mt19937 rng(20261214u);
  std::uniform_real_distribution<double> pos(-M_PI, M_PI), vel(-2.0, 2.0);
  KDL::JntArray q(n), qd(n), cor(n), grav(n);
  KDL::JntSpaceInertiaMatrix H(n);
  Vec qv(n), qdv(n), G(n), h(n);
  Mat N(n, n), C(n, n);
  for (int k = 0; k < 100; ++k) {
    for (int i = 0; i < n; ++i) {
      // Prismatic joints within +-0.5 m (their limits); angles anywhere.
      const bool prismatic = model->chain().joints[i].type == RigidBodyJoint::Type::kPrismatic;
      qv[i] = prismatic ? pos(rng) / (2.0 * M_PI) : pos(rng);
      qdv[i] = vel(rng);
      q(i) = qv[i];
      qd(i) = qdv[i];
    }
    ASSERT_EQ(dyn.JntToMass(q, H), 0);
    ASSERT_EQ(dyn.JntToCoriolis(q, qd, cor), 0);
    ASSERT_EQ(dyn.JntToGravity(q, grav), 0);
    model->inertia_bias(*data, theta, qv, qdv, N, h);
    model->gravity(*data, theta, qv, G);
    model->coriolis(*data, theta, qv, qdv, C);
    const Mat Hk = H.data;
    Vec ck(n), gk(n);
    for (int i = 0; i < n; ++i) ck[i] = cor(i), gk[i] = grav(i);
    const double sN = 1.0 + Hk.cwiseAbs().maxCoeff(), sC = 1.0 + ck.cwiseAbs().maxCoeff();
    const double sG = 1.0 + gk.cwiseAbs().maxCoeff();
    EXPECT_LT((N - Hk).cwiseAbs().maxCoeff(), 1e-10 * sN) << file << " N at q = " << qv.transpose();
    EXPECT_LT((G - gk).cwiseAbs().maxCoeff(), 1e-10 * sG) << file << " G at q = " << qv.transpose();
    // h - G = C qd, from the RNEA and from the Christoffel symbols alike.
    EXPECT_LT(((h - G) - ck).cwiseAbs().maxCoeff(), 1e-10 * sC) << file << " C qd at q = " << qv.transpose();
    EXPECT_LT((C * qdv - ck).cwiseAbs().maxCoeff(), 1e-10 * sC) << file << " C(q, qd) qd";
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, UrdfAgainstKdl, ::testing::ValuesIn(shipped_robots()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return fs::path(info.param).stem().string();
                         });

TEST(UrdfAgainstKdl, EveryShippedRobotIsChecked) {
  // The four robots of robots/README.md; a new robot joins the check by its file alone.
  EXPECT_GE(shipped_robots().size(), 4u);
}

}  // namespace
}  // namespace contrail
