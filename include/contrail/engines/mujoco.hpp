#pragma once
/// @file
/// MuJoCo as the true plant (simulation/engine.hpp): a robot's MJCF, or its
/// URDF read by MuJoCo's own importer, integrated by MuJoCo (Debian's
/// libmujoco-dev) while contrail's controllers, built from the nominal model,
/// close the loop. Optional: a build without MuJoCo has mujoco_available()
/// false and make_mujoco_engine() throws a usage Error that says so.
///
/// What each side contributes (docs/mujoco.md):
///   - the joints are matched by name to the model's coordinates (the order in
///     the file does not matter); a joint missing on either side, another
///     joint type or an extra degree of freedom is an error naming the joint;
///   - every MuJoCo body named like one of the model's links carries that
///     link's inertial values from the true plant's parameters theta(t)
///     (links.NAME.*, payload.*: the plant's parameters, a Monte Carlo draw),
///     diagonalised here in double precision, so the file's own inertials of
///     those bodies are replaced; a link the file merged into its parent body
///     is added to that body, as is the payload;
///   - the file contributes the kinematics, which are checked against the
///     model's when the engine is made (N(q) and h(q, qd) against mj_fullM and
///     qfrc_bias at three states, relative 1e-8: a disagreement names the joint
///     and the quantity), and the unmodelled dynamics that contrail's plant has
///     not: joint damping, armature, friction loss, joint limits and actuator
///     control or force ranges (input saturation). `extras: false` removes them;
///   - gravity is the model's (model.gravity), contacts are off for a URDF
///     (its collision geometry is not read), and the input R u - F(t, q, qd)
///     (the plant's R and disturbances, evaluated at the start of each step)
///     goes to the motor actuator on each joint (ctrl = force / (gain x gear),
///     clipped by MuJoCo to ctrlrange and forcerange), or to qfrc_applied for
///     a joint without one.

#include <memory>
#include <string>

#include "contrail/core/types.hpp"
#include "contrail/models/rigid_body.hpp"
#include "contrail/simulation/engine.hpp"
#include "contrail/studies/run.hpp"

namespace contrail {

/// How MuJoCo integrates the plant.
struct MujocoPlantOptions {
  std::string file;                ///< an MJCF (<mujoco>) or a URDF (<robot>) file
  double timestep = 0.0;           ///< MuJoCo's step [s]; 0: simulation.dt (the MJCF's own option is replaced)
  std::string integrator = "rk4";  ///< MuJoCo's integrator: rk4 | euler | implicit
  /// false: without the file's joint damping, armature, friction loss, joint
  /// limits and actuator limits (the rigid-body plant alone, which contrail's
  /// own plant integrates too).
  bool extras = true;
};

/// Whether this build has MuJoCo and its library loads here (it is loaded
/// when first used, not at start).
bool mujoco_available();
/// MuJoCo's version ("2.2.2"), or "" without MuJoCo (or where it cannot be loaded).
std::string mujoco_version();
/// The integrators `integrator` accepts.
inline const char* mujoco_integrators() { return "rk4, euler or implicit"; }

/// Loads options.file into a MuJoCo engine for the robot `model` and checks it
/// (file comment) with the parameters `theta` (the true plant's at t0). Throws
/// a usage Error with a one-line reason ("joint 'iiwa_joint_3': ...", "FILE:
/// MuJoCo cannot load it: ...").
std::shared_ptr<const PlantEngine> make_mujoco_engine(std::shared_ptr<const RigidBodyModel> model, CVecRef theta,
                                                      const MujocoPlantOptions& options);

/// Frames of a run (contrail run --frames).
struct FrameOptions {
  double fps =
      30.0;  ///< frames per simulated second (a frame at every recorded sample when the output grid is coarser)
  int width = 640, height = 480;
};

/// "" when this build can render MuJoCo frames here (MuJoCo, EGL, a GL
/// driver), else a one-line reason. Never throws.
std::string mujoco_frames_unavailable();

/// Renders the recorded run `trajectory` of `plant` with MuJoCo into
/// dir/frame_00000.png, frame_00001.png, ... (the folder is made) and returns
/// the number of frames. The plant's MuJoCo engine draws it, with the run's
/// parameters at t0; a plant of contrail's own engine is drawn from its
/// model's URDF (`model_file`). A free camera frames the whole robot; a URDF's
/// links, which MuJoCo reads without geometry, are drawn as their equivalent
/// inertia boxes. Throws a usage Error when frames cannot be made (no MuJoCo,
/// no offscreen GL context, a model that is not a robot).
int write_mujoco_frames(const TruePlant& plant, const std::string& model_file, const TrajectoryRecorder& trajectory,
                        const std::string& dir, const FrameOptions& options = {});

}  // namespace contrail
