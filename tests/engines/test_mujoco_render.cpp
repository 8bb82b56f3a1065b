// The offscreen MuJoCo renderer (src/engines/mujoco_render.hpp, issue 13): a small MJCF (a floor,
// and a red box and a blue capsule on a hinge) rendered at 160x120 through EGL's surfaceless
// platform. Checked: the PNG decodes to the frame's size and shows both geoms; two joint angles
// give two images; the same state gives the same pixels (twice from one renderer, and from a
// second renderer); a robot without visible geoms shows its inertia boxes; bad sizes are usage
// errors. Rendering is required, not skipped, where the renderer is built: scripts/packages.txt
// installs what it needs (libegl-dev, libgl1-mesa-dri), so a failure here is a real one.

#include <gtest/gtest.h>
#include <lodepng.h>
#include <mujoco/mujoco.h>

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <ios>
#include <iterator>
#include <memory>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "contrail/core/error.hpp"
#include "engines/mujoco_render.hpp"
#include "support/cli.hpp"

namespace contrail {
namespace {

constexpr int kWidth = 160;
constexpr int kHeight = 120;

constexpr const char* kArm = R"(<mujoco>
  <worldbody>
    <light pos="0 0 3"/>
    <geom type="plane" size="1 1 0.1" rgba="0.3 0.3 0.3 1"/>
    <body pos="0 0 0.5">
      <joint name="hinge" type="hinge" axis="0 1 0"/>
      <geom type="box" size="0.1 0.1 0.1" rgba="1 0 0 1"/>
      <geom type="capsule" fromto="0 0 0 0.5 0 0" size="0.04" rgba="0 0 1 1"/>
    </body>
  </worldbody>
</mujoco>)";

// As a URDF robot without meshes arrives: bodies with inertias and no geoms.
constexpr const char* kNoGeoms = R"(<mujoco>
  <worldbody>
    <body pos="0 0 0.5">
      <joint name="a" type="hinge" axis="0 1 0"/>
      <inertial pos="0.2 0 0" mass="2" diaginertia="0.01 0.05 0.05"/>
      <body pos="0.4 0 0">
        <joint name="b" type="hinge" axis="0 1 0"/>
        <inertial pos="0.15 0 0" mass="1" diaginertia="0.005 0.02 0.02"/>
      </body>
    </body>
  </worldbody>
</mujoco>)";

using ModelPtr = std::unique_ptr<mjModel, void (*)(mjModel*)>;
using DataPtr = std::unique_ptr<mjData, void (*)(mjData*)>;

class MujocoRender : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = contrail::testing::make_scratch("contrail_render_" + std::string(info->name()) + "_");
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  ModelPtr load(const char* xml) const {
    const std::filesystem::path file = dir_ / "model.xml";
    std::ofstream(file) << xml;
    char error[1000] = "";
    ModelPtr m(mj_loadXML(file.c_str(), nullptr, error, sizeof error), mj_deleteModel);
    EXPECT_TRUE(m) << error;
    return m;
  }

  // The state with every joint at `angle`, positions and geometry computed.
  static DataPtr state(const mjModel* m, double angle) {
    DataPtr d(mj_makeData(m), mj_deleteData);
    for (int i = 0; i < m->nq; ++i) d->qpos[i] = angle;
    mj_forward(m, d.get());
    return d;
  }

  std::filesystem::path dir_;
};

// Pixels whose colour is clearly of one channel (lit and shaded faces of a pure-colour geom).
std::size_t count_dominant(const std::vector<unsigned char>& rgb, int channel) {
  std::size_t n = 0;
  for (std::size_t i = 0; i + 2 < rgb.size(); i += 3) {
    const int c = rgb[i + static_cast<std::size_t>(channel)];
    const int o1 = rgb[i + static_cast<std::size_t>((channel + 1) % 3)];
    const int o2 = rgb[i + static_cast<std::size_t>((channel + 2) % 3)];
    if (c > 60 && c > 2 * o1 && c > 2 * o2) ++n;
  }
  return n;
}

bool uniform(const std::vector<unsigned char>& rgb) {
  for (std::size_t i = 3; i < rgb.size(); ++i)
    if (rgb[i] != rgb[i % 3]) return false;
  return true;
}

TEST_F(MujocoRender, OffscreenContextIsAvailable) { EXPECT_EQ(offscreen_unavailable_reason(), ""); }

TEST_F(MujocoRender, WritesAPngOfTheFrameSizeShowingTheGeoms) {
  const ModelPtr m = load(kArm);
  ASSERT_TRUE(m);
  const DataPtr d = state(m.get(), 0.3);
  OffscreenRenderer renderer(m.get(), kWidth, kHeight);
  EXPECT_EQ(renderer.width(), kWidth);
  EXPECT_EQ(renderer.height(), kHeight);
  const std::string path = (dir_ / "frame.png").string();
  renderer.write_png(d.get(), path);
  ASSERT_TRUE(std::filesystem::is_regular_file(path));

  std::vector<unsigned char> image;
  unsigned w = 0, h = 0;
  const unsigned code = lodepng::decode(image, w, h, path, LCT_RGB, 8);
  ASSERT_EQ(code, 0u) << lodepng_error_text(code);
  EXPECT_EQ(w, static_cast<unsigned>(kWidth));
  EXPECT_EQ(h, static_cast<unsigned>(kHeight));
  ASSERT_EQ(image.size(), static_cast<std::size_t>(kWidth * kHeight * 3));
  EXPECT_FALSE(uniform(image));
  EXPECT_GT(count_dominant(image, 0), 20u) << "the red box is not in the frame";
  EXPECT_GT(count_dominant(image, 2), 20u) << "the blue capsule is not in the frame";
  // The file holds what render_rgb returns (top row first).
  EXPECT_EQ(image, renderer.render_rgb(d.get()));
}

TEST_F(MujocoRender, DifferentJointAnglesGiveDifferentImages) {
  const ModelPtr m = load(kArm);
  ASSERT_TRUE(m);
  OffscreenRenderer renderer(m.get(), kWidth, kHeight);
  const std::vector<unsigned char> a = renderer.render_rgb(state(m.get(), 0.0).get());
  const std::vector<unsigned char> b = renderer.render_rgb(state(m.get(), 1.2).get());
  ASSERT_EQ(a.size(), b.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differing += a[i] != b[i] ? 1 : 0;
  EXPECT_GT(differing, 100u);
}

TEST_F(MujocoRender, TheSameStateRendersIdentically) {
  const ModelPtr m = load(kArm);
  ASSERT_TRUE(m);
  const DataPtr d = state(m.get(), 0.7);
  OffscreenRenderer renderer(m.get(), kWidth, kHeight);
  const std::vector<unsigned char> first = renderer.render_rgb(d.get());
  // Another state in between, so that nothing is left over from the first frame by chance.
  (void)renderer.render_rgb(state(m.get(), -0.4).get());
  EXPECT_EQ(first, renderer.render_rgb(d.get()));
  const std::string p1 = (dir_ / "a.png").string(), p2 = (dir_ / "b.png").string();
  renderer.write_png(d.get(), p1);
  {
    OffscreenRenderer second(m.get(), kWidth, kHeight);
    EXPECT_EQ(first, second.render_rgb(d.get()));
    second.write_png(d.get(), p2);
  }
  std::ifstream f1(p1, std::ios::binary), f2(p2, std::ios::binary);
  const std::vector<char> b1((std::istreambuf_iterator<char>(f1)), std::istreambuf_iterator<char>());
  const std::vector<char> b2((std::istreambuf_iterator<char>(f2)), std::istreambuf_iterator<char>());
  EXPECT_FALSE(b1.empty());
  EXPECT_EQ(b1, b2);
  // The first renderer still works after the second one's context is gone.
  EXPECT_EQ(first, renderer.render_rgb(d.get()));
}

TEST_F(MujocoRender, ShowsInertiaBoxesWhenNoBodyHasAVisibleGeom) {
  const ModelPtr m = load(kNoGeoms);
  ASSERT_TRUE(m);
  OffscreenRenderer renderer(m.get(), kWidth, kHeight);
  const std::vector<unsigned char> a = renderer.render_rgb(state(m.get(), 0.0).get());
  const std::vector<unsigned char> b = renderer.render_rgb(state(m.get(), 0.8).get());
  EXPECT_FALSE(uniform(a));
  EXPECT_NE(a, b);
}

TEST_F(MujocoRender, BadFrameSizesAreUsageErrors) {
  const ModelPtr m = load(kArm);
  ASSERT_TRUE(m);
  for (const auto& [w, h] : {std::pair{0, 120}, std::pair{160, -1}, std::pair{1 << 20, 120}}) {
    try {
      OffscreenRenderer renderer(m.get(), w, h);
      ADD_FAILURE() << w << "x" << h << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kUsage);
      EXPECT_NE(std::string(e.what()).find("frame size"), std::string::npos) << e.what();
    }
  }
}

TEST_F(MujocoRender, AnUnwritablePathIsAnIoError) {
  const ModelPtr m = load(kArm);
  ASSERT_TRUE(m);
  OffscreenRenderer renderer(m.get(), kWidth, kHeight);
  try {
    renderer.write_png(state(m.get(), 0.0).get(), (dir_ / "missing" / "frame.png").string());
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kIo);
    EXPECT_NE(std::string(e.what()).find("cannot write"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace contrail
