"""contrail.Model: the nominal model's terms, batches, and the exact derivatives
against central finite differences, for built-in and URDF models."""

import os

import numpy as np
import pytest

import contrail
from conftest import REPO

SCENARIOS = {
    "cart_pendulum": None,
    "two_link_arm": os.path.join(REPO, "examples", "two_link_arm.yaml"),
    "urdf_iiwa14": os.path.join(REPO, "examples", "iiwa14_payload.yaml"),
}


@pytest.fixture(scope="module", params=sorted(SCENARIOS))
def model(request):
    return contrail.load_scenario(SCENARIOS[request.param]).model


def states(model, count, seed=0):
    rng = np.random.default_rng(seed)
    n = model.dof
    return rng.uniform(-1, 1, (count, n)), rng.uniform(-1, 1, (count, n)), rng.uniform(-1, 1, (count, n))


def test_inertia_is_symmetric_positive_definite(model):
    q, _, _ = states(model, 20)
    N = model.N(q)
    assert N.shape == (20, model.dof, model.dof)
    np.testing.assert_allclose(N, np.transpose(N, (0, 2, 1)), rtol=0, atol=1e-12 * np.abs(N).max())
    assert np.all(np.linalg.eigvalsh(N) > 0)


def test_batch_equals_single_states(model):
    q, qd, u = states(model, 5)
    Nb, hb, ab = model.N(q), model.h(q, qd), model.forward_dynamics(q, qd, u)
    for k in range(5):
        np.testing.assert_array_equal(Nb[k], model.N(q[k]))
        np.testing.assert_array_equal(hb[k], model.h(q[k], qd[k]))
        np.testing.assert_array_equal(ab[k], model.forward_dynamics(q[k], qd[k], u[k]))


def test_h_is_C_qd_plus_G(model):
    q, qd, _ = states(model, 10)
    C, G = model.C(q, qd), model.G(q)
    np.testing.assert_allclose(model.h(q, qd), np.einsum("bij,bj->bi", C, qd) + G, rtol=1e-10, atol=1e-10)


def test_forward_and_inverse_dynamics_are_inverse(model):
    q, qd, u = states(model, 10)
    qdd = model.forward_dynamics(q, qd, u)
    np.testing.assert_allclose(model.inverse_dynamics(q, qd, qdd), u, rtol=1e-9, atol=1e-9)


def central(f, x, dx, step):
    return (f(x + step * dx) - f(x - step * dx)) / (2 * step)


def test_jvp_against_finite_differences(model):
    q, qd, dq = states(model, 4, seed=1)
    dqd = np.random.default_rng(2).uniform(-1, 1, q.shape)
    N, h, dN, dh = model.inertia_bias_jvp(q, qd, dq, dqd)
    np.testing.assert_array_equal(N, model.N(q))
    step = 1e-6
    for k in range(len(q)):
        fdN = central(lambda x: model.N(x), q[k], dq[k], step)
        fdh = (model.h(q[k] + step * dq[k], qd[k] + step * dqd[k]) - model.h(q[k] - step * dq[k], qd[k] - step * dqd[k])) / (
            2 * step
        )
        # Central differences: truncation O(step^2) and round-off eps |f| / step.
        tol = 1e-6 * (1 + np.abs(N[k]).max() + np.abs(h[k]).max())
        np.testing.assert_allclose(dN[k], fdN, rtol=0, atol=tol)
        np.testing.assert_allclose(dh[k], fdh, rtol=0, atol=tol)


def test_forward_dynamics_derivatives_against_finite_differences(model):
    q, qd, u = states(model, 3, seed=3)
    A, B = model.forward_dynamics_derivatives(q, qd, u)
    n = model.dof
    step = 1e-6
    for k in range(len(q)):
        a = model.forward_dynamics(q[k], qd[k], u[k])
        tol = 1e-5 * (1 + np.abs(a).max())
        for j in range(n):
            e = np.zeros(n)
            e[j] = 1.0
            fq = central(lambda x: model.forward_dynamics(x, qd[k], u[k]), q[k], e, step)
            fqd = central(lambda x: model.forward_dynamics(q[k], x, u[k]), qd[k], e, step)
            np.testing.assert_allclose(A[k][:, j], fq, rtol=0, atol=tol)
            np.testing.assert_allclose(B[k][:, j], fqd, rtol=0, atol=tol)


def test_skew_symmetry_of_Ndot_minus_2C(model):
    q, qd, _ = states(model, 5, seed=4)
    _, _, Ndot, _ = model.inertia_bias_jvp(q, qd, qd, np.zeros_like(qd))  # dN along qd = dN/dt
    S = Ndot - 2 * model.C(q, qd)
    np.testing.assert_allclose(S, -np.transpose(S, (0, 2, 1)), rtol=0, atol=1e-9 * (1 + np.abs(S).max()))


def test_gravity_is_the_gradient_of_the_potential(model):
    q, _, _ = states(model, 3, seed=5)
    n = model.dof
    for k in range(len(q)):
        grad = [central(lambda x: model.potential_energy(x), q[k], np.eye(n)[j], 1e-6) for j in range(n)]
        np.testing.assert_allclose(model.G(q[k]), np.array(grad, dtype=float), rtol=0, atol=1e-6 * (1 + np.abs(grad).max()))


def test_energy_and_parameters(model):
    q, qd, _ = states(model, 2, seed=6)
    N = model.N(q)
    kinetic = 0.5 * np.einsum("bi,bij,bj->b", qd, N, qd)
    np.testing.assert_allclose(model.energy(q, qd), kinetic + model.potential_energy(q), rtol=1e-12)
    assert set(model.parameters) == set(model.parameter_units)
    assert model.theta.shape == (len(model.parameters),)
    assert model.R.shape == (model.dof, model.dof)
    assert len(model.coordinate_names) == model.dof


def test_wrong_shapes_raise_scenario_error(paper):
    m = paper.model
    with pytest.raises(contrail.ScenarioError, match=r"q: expected shape \(2,\)"):
        m.N(np.zeros(3))
    with pytest.raises(contrail.ScenarioError, match="batch size"):
        m.h(np.zeros((4, 2)), np.zeros((5, 2)))
    with pytest.raises(contrail.ScenarioError):
        m.forward_dynamics(np.zeros((2, 2, 2)), np.zeros(2), np.zeros(2))
