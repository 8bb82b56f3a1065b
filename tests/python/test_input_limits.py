"""Actuator limits of the true plant (plant.input_limits, plant.input_rate_limits) from Python."""

import numpy as np
import pytest

import contrail

LIMITS = [300.0, 50.0]  # N on the cart, N m on the pendulum: far below CBR's initial demand


@pytest.fixture(scope="module")
def limited():
    s = contrail.load_scenario(None, {"plant.input_limits": LIMITS, "simulation.horizon": 2})
    return contrail.run(s, controllers=["cbr"])["cbr"]


def test_applied_input_within_the_limits_and_the_command_beyond(limited):
    assert limited.u_applied is not None
    assert limited.columns[-2:] == ["u_applied_1", "u_applied_2"]
    for i, lim in enumerate(LIMITS):
        assert np.max(np.abs(limited.u_applied[:, i])) <= lim
        assert np.max(np.abs(limited.u[:, i])) > lim
    # Where the command is within the limit, the plant applies it as it is.
    inside = np.abs(limited.u) <= np.asarray(LIMITS)
    assert np.array_equal(limited.u_applied[inside], limited.u[inside])
    sat = limited.metrics["saturated_time"]
    assert sat[0] > 0 and sat[0] < 2


def test_without_limits_there_is_no_applied_column():
    r = contrail.run(contrail.load_scenario(None, {"simulation.horizon": 0.2}), controllers=["lbr"])["lbr"]
    assert r.u_applied is None and r.data.shape[1] == 1 + 7 * 2
    assert r.metrics["saturated_time"] == [0.0, 0.0]


def test_bad_limits_are_located_errors():
    with pytest.raises(contrail.ScenarioError, match=r"plant\.input_limits\[0\]: must be > 0"):
        contrail.load_scenario(None, {"plant.input_limits": [-1, 2]})
    with pytest.raises(contrail.ScenarioError, match="plant.input_rate_limits: needs a sampled-data loop"):
        contrail.load_scenario(None, {"plant.input_rate_limits": [1000, 100]})


def test_rate_limit_in_a_sampled_loop():
    s = contrail.load_scenario(
        None,
        {
            "plant.input_rate_limits": [2.0e4, 2.0e3],
            "simulation.control_rate": 1000,
            "simulation.output_dt": 1.0e-3,
            "simulation.horizon": 0.5,
        },
    )
    r = contrail.run(s, controllers=["cbr"])["cbr"]
    steps = np.abs(np.diff(r.u_applied, axis=0))
    assert np.all(steps <= np.array([2.0e4, 2.0e3]) * 1e-3 * (1 + 1e-9))
    assert np.max(np.abs(np.diff(r.u, axis=0))[:, 0]) > 2.0e4 * 1e-3
