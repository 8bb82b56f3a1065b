"""contrail.Controller in a user's own loop: SciPy's solve_ivp driving contrail's
CBR on the true plant reproduces the built-in run."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import contrail

HORIZON = 3.0
OVERRIDES = {"simulation.horizon": HORIZON, "simulation.rtol": 1e-10, "simulation.atol": 1e-12}


@pytest.fixture(scope="module")
def scenario():
    return contrail.load_scenario(None, OVERRIDES)


@pytest.fixture(scope="module")
def builtin(scenario):
    return contrail.run(scenario)


@pytest.mark.parametrize("name", ["cbr", "lbr"])
def test_solve_ivp_with_contrail_controller_reproduces_the_builtin_run(scenario, builtin, name):
    ctrl = scenario.controller(name)
    plant = scenario.true_plant()
    n = scenario.dof

    def rhs(t, x):
        q, qd = x[:n], x[n:]
        qr, qrd, qrdd = scenario.reference(t)
        u = ctrl.compute(t, q, qd, qr, qrd, qrdd)
        return np.concatenate([qd, plant.acceleration(t, q, qd, u)])

    ref = builtin[name]
    t_eval = ref.t[::50]
    sol = solve_ivp(
        rhs,
        (scenario.t0, scenario.t0 + HORIZON),
        np.concatenate([scenario.q0, scenario.dq0]),
        method="Radau",
        t_eval=t_eval,
        rtol=1e-10,
        atol=1e-12,
    )
    assert sol.success, sol.message
    x_ref = np.hstack([ref.q[::50], ref.dq[::50]])
    # Both integrations are run at rtol 1e-10, atol 1e-12; the states are of
    # order 1 (m, rad, m/s, rad/s) and the loop contracts, so the two agree
    # far inside 1e-6.
    np.testing.assert_allclose(sol.y.T, x_ref, rtol=0, atol=1e-6)
    # The input along the Python trajectory equals the recorded one.
    k = len(t_eval) // 2
    qr, qrd, qrdd = scenario.reference(t_eval[k])
    u = ctrl.compute(t_eval[k], sol.y[:n, k], sol.y[n:, k], qr, qrd, qrdd)
    np.testing.assert_allclose(u, ref.u[::50][k], rtol=1e-4, atol=1e-3)


def test_compute_matches_the_recorded_input_and_is_repeatable(scenario, builtin):
    ctrl = scenario.controller("cbr")
    r = builtin["cbr"]
    for k in (0, 100, 2000):
        qr, qrd, qrdd = scenario.reference(r.t[k])
        np.testing.assert_array_equal(qr, r.qr[k])
        u1 = ctrl.compute(r.t[k], r.q[k], r.dq[k], qr, qrd, qrdd)
        u2 = scenario.controller("cbr").compute(r.t[k], r.q[k], r.dq[k], qr, qrd, qrdd)
        np.testing.assert_array_equal(u1, u2)  # a fresh workspace gives the same input
        # The run records u from the dynamics (docs/scenario-format.md, "The
        # input at output samples"): equal to the controller's to integration accuracy.
        np.testing.assert_allclose(u1, r.u[k], rtol=1e-5, atol=1e-4 * np.abs(r.u).max())


def test_input_jacobian_against_finite_differences(scenario):
    ctrl = scenario.controller("cbr")
    t = 0.7
    qr, qrd, qrdd = scenario.reference(t)
    q, qd = qr + np.array([0.01, -0.02]), qrd + np.array([0.03, 0.01])
    u, du_dq, du_dqd = ctrl.input_jacobian(t, q, qd, qr, qrd, qrdd)
    np.testing.assert_allclose(u, ctrl.compute(t, q, qd, qr, qrd, qrdd), rtol=1e-12)
    h = 1e-6
    for j in range(2):
        e = np.eye(2)[j]
        fq = (ctrl.compute(t, q + h * e, qd, qr, qrd, qrdd) - ctrl.compute(t, q - h * e, qd, qr, qrd, qrdd)) / (2 * h)
        fqd = (ctrl.compute(t, q, qd + h * e, qr, qrd, qrdd) - ctrl.compute(t, q, qd - h * e, qr, qrd, qrdd)) / (2 * h)
        scale = 1 + np.abs(du_dq).max()
        np.testing.assert_allclose(du_dq[:, j], fq, rtol=0, atol=1e-6 * scale)
        np.testing.assert_allclose(du_dqd[:, j], fqd, rtol=0, atol=1e-6 * scale)


def test_traits_and_gain(scenario):
    cbr, lbr = scenario.controller("cbr"), scenario.controller("lbr")
    assert cbr.type == "cbr_direct" and cbr.traits["condition"] == "theorem1_17"
    assert cbr.traits["eps"] == pytest.approx(4.0)
    np.testing.assert_array_equal(cbr.traits["parameters"]["J"], 400 * np.eye(2))
    K = cbr.incremental_gain(scenario.q0, scenario.dq0, np.zeros(2))
    assert K.shape == (2, 4) and np.all(np.isfinite(K))
    assert lbr.incremental_gain(scenario.q0, scenario.dq0, np.zeros(2)) is None


def test_bad_arguments_raise(scenario):
    ctrl = scenario.controller("cbr")
    z = np.zeros(2)
    with pytest.raises(contrail.ScenarioError, match="expected 2 values"):
        ctrl.compute(0.0, np.zeros(3), z, z, z, z)
    with pytest.raises(contrail.ScenarioError, match="no controller named 'nope'"):
        scenario.controller("nope")
    with pytest.raises(TypeError):
        ctrl.compute(0.0, "x", z, z, z, z)
