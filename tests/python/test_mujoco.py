"""The MuJoCo plant from Python: examples/iiwa14_mujoco.yaml through contrail.run."""

import os

import numpy as np
import pytest

import contrail

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "iiwa14_mujoco.yaml")

pytestmark = pytest.mark.skipif(not contrail.mujoco_version(), reason="built without MuJoCo")


def test_runs_on_mujoco_and_says_so():
    s = contrail.load_scenario(EXAMPLE, {"simulation.horizon": 0.5})
    runs = contrail.run(s, controllers=["computed_torque"])
    r = runs["computed_torque"]
    assert r.ok
    engine = r.summary["engine"]
    assert engine["name"] == "mujoco" and engine["steps"] == 500 and engine["timestep"] == pytest.approx(1e-3)
    assert r.t[-1] == pytest.approx(0.5) and len(r.t) == 51
    assert np.all(np.isfinite(r.q))


def test_extras_change_the_run():
    # Damping and armature are MuJoCo's alone: removing them changes the trajectory.
    on = contrail.run(contrail.load_scenario(EXAMPLE, {"simulation.horizon": 0.5}), controllers=["computed_torque"])
    off = contrail.run(
        contrail.load_scenario(EXAMPLE, {"simulation.horizon": 0.5, "plant.extras": False}),
        controllers=["computed_torque"],
    )
    assert np.max(np.abs(on["computed_torque"].q - off["computed_torque"].q)) > 1e-6


def test_mismatch_is_a_scenario_error():
    with pytest.raises(contrail.ScenarioError, match="simulation.output_dt"):
        contrail.load_scenario(EXAMPLE, {"simulation.output_dt": 1e-4})
