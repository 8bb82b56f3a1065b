#!/usr/bin/env python3
"""SciPy baseline for contrail's paper scenario (issue 5).

What a user without contrail would write: the cart with an inverted pendulum
(docs/method.md §3.1, model A), the paper's sinusoidal reference, and the direct
CBR controller of Theorem 1, eq. (16), integrated along the straight-line
geodesic with the paper's left-point Euler rule (docs/method.md §5.1, eq. (24)),
simulated with scipy.integrate.solve_ivp.

Written from the method description, docs/method.md (§3.1, §4, §5, §5.1, §11), not
from contrail's C++ sources, so that it is an independent check of the numbers
as well as a timing baseline. Only numpy and scipy are used.

The closed loop is stiff (its fast mode is near -2000 1/s), so an expert picks an
implicit or stiffness-switching method: the default is LSODA. Every method runs
at the scenario's tolerances, rtol 1e-8 and atol 1e-10, unless --rtol/--atol say
otherwise. The implicit methods (LSODA, BDF, Radau) use SciPy's own
finite-difference Jacobian (jac=None, the default): the controller's Jacobian
would need the derivative of the geodesic integration, which is not something a
user writes by hand, and no sparsity hint helps (the two acceleration rows depend
on all four states, so the 4x4 Jacobian has no zero structure to exploit).

Usage:
  scipy_baseline.py [--method LSODA|BDF|Radau|RK45|DOP853] [--rtol R] [--atol A]
                    [--reference REF.json]
REF.json is this script's own output from a tight run, e.g.
  scipy_baseline.py --method Radau --rtol 1e-12 --atol 1e-14 > REF.json
(the same right-hand side, so the difference is the integration error alone).

Output: one JSON object on stdout with the method and tolerances, e(t) at
t = 1, 2, 3, 5 s, the wall time of solve_ivp alone ("wall_solve_s"), of the
whole script up to the print ("wall_total_s", including the imports),
solve_ivp's counters (nfev, njev, nlu; note that SciPy's BDF and Radau do not
count the finite-difference Jacobian's evaluations in nfev, LSODA does) and
"rhs_calls", every call of the right-hand side counted here (Jacobian columns
included). With --reference: "ref" (the reference's method and tolerances) and
"ref_diff", t -> max over the two coordinates of |e - e_ref|, and its maximum
"ref_diff_max".
"""

import time

T_START = time.perf_counter()  # "total" includes importing numpy and scipy

import argparse
import json
import math
import sys

import numpy as np
from scipy.integrate import solve_ivp


# --------------------------------------------------------------------------
# Model A (docs/method.md §3.1): q = [chi, theta], u = [F, tau], R = I.
#   N = [[M + m, -m l sin th], [-m l sin th, m l^2]]
#   C = [[0, -m l thd cos th], [0, 0]]
#   G = [0, m g l cos th]
# so the bias h = C qd + G = [-m l cos(th) thd^2, m g l cos(th)].
# --------------------------------------------------------------------------

def inertia(q, p):
    """N(q) for parameters p = (M, m, l, g)."""
    M, m, l, _ = p
    s = math.sin(q[1])
    return np.array([[M + m, -m * l * s],
                     [-m * l * s, m * l * l]])


def bias(q, qd, p):
    """h(q, qd) = C(q, qd) qd + G(q)."""
    _, m, l, g = p
    c = math.cos(q[1])
    return np.array([-m * l * c * qd[1] ** 2,
                     m * g * l * c])


def forward_dynamics(q, qd, u, p):
    """FD(q, qd, u) = N(q)^-1 (R u - h(q, qd)), R = I."""
    return np.linalg.solve(inertia(q, p), u - bias(q, qd, p))


def inverse_dynamics(q, qd, qdd, p):
    """ID(q, qd, qdd) = R^-1 (N(q) qdd + h(q, qd)), R = I."""
    return inertia(q, p) @ qdd + bias(q, qd, p)


def n_times_fd_jacobians(q, qd, u, p):
    """N(q) dFD/dq and N(q) dFD/dqd at fixed u, exact (hand-derived).

    Differentiating N a = u - h, with a = FD(q, qd, u), gives
        N dFD/dq_k  = -(dN/dq_k) a - dh/dq_k,
        N dFD/dqd_k = -dh/dqd_k.
    Only theta enters N and h, and only thetadot enters h besides it:
        dN/dth  = [[0, -m l cos th], [-m l cos th, 0]]
        dh/dth  = [m l sin(th) thd^2, -m g l sin th]
        dh/dthd = [-2 m l cos(th) thd, 0]
    and every derivative with respect to chi or chidot is zero, so the chi
    columns are zero. The gain (16) needs exactly these products (it
    multiplies the Jacobians by N), so no second solve is needed;
    fd_jacobians below returns the Jacobians themselves.
    """
    _, m, l, g = p
    s, c = math.sin(q[1]), math.cos(q[1])
    a = forward_dynamics(q, qd, u, p)
    thd = qd[1]
    # column theta of N dFD/dq: -(dN/dth) a - dh/dth
    nq = np.array([[0.0, m * l * c * a[1] - m * l * s * thd * thd],
                   [0.0, m * l * c * a[0] + m * g * l * s]])
    # column thetadot of N dFD/dqd: -dh/dthd
    nqd = np.array([[0.0, 2.0 * m * l * c * thd],
                    [0.0, 0.0]])
    return nq, nqd


def fd_jacobians(q, qd, u, p):
    """dFD/dq and dFD/dqd themselves (not used by the controller; for checking
    the hand derivation, e.g. against complex-step differentiation)."""
    nq, nqd = n_times_fd_jacobians(q, qd, u, p)
    Nq = inertia(q, p)
    return np.linalg.solve(Nq, nq), np.linalg.solve(Nq, nqd)


# --------------------------------------------------------------------------
# Scenario (docs/method.md §11).
# --------------------------------------------------------------------------

NOMINAL = (10.0, 1.0, 1.0, 9.8)          # (M, m, l, g): what the controller knows


def true_params(t):
    """The true plant (5): middle of the paper's ranges, time-varying gravity."""
    return (11.0, 1.1, 0.9, 9.8 + math.sin(t))


def reference(t):
    """qr = [sin t, 1.5 - cos t] and its analytic derivatives."""
    s, c = math.sin(t), math.cos(t)
    return (np.array([s, 1.5 - c]),
            np.array([c, s]),
            np.array([-s, c]))


J_GAIN = 400.0 * np.eye(2)   # the paper's 400_{2x2}, read as 400 I
P_GAIN = 400.0 * np.eye(2)
EPS = 4.0
N_GEODESIC = 10              # Euler steps along the geodesic

Q0 = np.array([2.0, 1.0])
QD0 = np.array([0.1, 0.1])
HORIZON = 10.0
OUTPUT_DT = 1e-3
REPORT_TIMES = (1.0, 2.0, 3.0, 5.0)


# --------------------------------------------------------------------------
# Direct CBR controller (Theorem 1) along the geodesic (24).
# --------------------------------------------------------------------------

def incremental_gain(q, qd, u, p=NOMINAL):
    """K(x, u) = (1 + eps) R^-1 N(q) [-df2/de - J, -df2/ded - P], eq. (16).

    df2/de = dFD/dq and df2/ded = dFD/dqd of the nominal model at (q, qd, u),
    with q = qr + e, qd = qrd + ed (docs/method.md §4). R = I.
    """
    nq, nqd = n_times_fd_jacobians(q, qd, u, p)
    Nq = inertia(q, p)
    # (1 + eps) N [-dFD/dq - J, -dFD/dqd - P] = (1 + eps) [-N dFD/dq - N J, -N dFD/dqd - N P]
    return (1.0 + EPS) * np.hstack((-nq - Nq @ J_GAIN, -nqd - Nq @ P_GAIN))


def cbr_direct(t, q, qd):
    """u = u(1) of du/ds = K(s x, u) x, u(0) = u*, by N_g left-point Euler steps."""
    qr, qrd, qrdd = reference(t)
    e, ed = q - qr, qd - qrd
    x = np.concatenate((e, ed))

    u = inverse_dynamics(qr, qrd, qrdd, NOMINAL)       # target input u*
    for j in range(N_GEODESIC):
        s = j / N_GEODESIC
        K = incremental_gain(qr + s * e, qrd + s * ed, u)
        u = u + (K @ x) / N_GEODESIC
    return u


RHS_CALLS = 0


def closed_loop(t, y):
    """State y = [q, qd] of the TRUE plant under the CBR input."""
    global RHS_CALLS
    RHS_CALLS += 1
    q, qd = y[:2], y[2:]
    u = cbr_direct(t, q, qd)
    qdd = forward_dynamics(q, qd, u, true_params(t))
    return np.concatenate((qd, qdd))


METHODS = ("LSODA", "BDF", "Radau", "RK45", "DOP853")


def parse_args(argv):
    ap = argparse.ArgumentParser(description="SciPy baseline for contrail's paper scenario.")
    ap.add_argument("--method", choices=METHODS, default="LSODA",
                    help="solve_ivp method (default LSODA: the loop is stiff)")
    ap.add_argument("--rtol", type=float, default=1e-8, help="default 1e-8, the scenario's")
    ap.add_argument("--atol", type=float, default=1e-10, help="default 1e-10, the scenario's")
    ap.add_argument("--reference", metavar="REF.json",
                    help="output of a tight run of this script; adds ref_diff")
    return ap.parse_args(argv)


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    n_out = int(round(HORIZON / OUTPUT_DT)) + 1
    t_eval = np.linspace(0.0, HORIZON, n_out)        # 1 ms grid, ends at the horizon
    y0 = np.concatenate((Q0, QD0))

    t0 = time.perf_counter()
    sol = solve_ivp(closed_loop, (0.0, HORIZON), y0, method=args.method,
                    rtol=args.rtol, atol=args.atol, dense_output=False, t_eval=t_eval)
    wall_solve = time.perf_counter() - t0
    if not sol.success:
        print(json.dumps({"status": "failed", "method": args.method, "message": sol.message}))
        return 1

    errors = {}
    for tr in REPORT_TIMES:
        k = int(round(tr / OUTPUT_DT))
        qr, _, _ = reference(sol.t[k])
        e = sol.y[:2, k] - qr
        errors[f"{tr:g}"] = [float(e[0]), float(e[1])]

    result = {
        "status": "ok",
        "method": args.method,
        "rtol": args.rtol,
        "atol": args.atol,
        "jacobian": "finite differences (scipy default)" if args.method in ("LSODA", "BDF", "Radau")
                    else "none (explicit)",
        "e": errors,                       # t -> [e_1, e_2]
        "nfev": int(sol.nfev),
        "njev": int(sol.njev),
        "nlu": int(sol.nlu),
        "rhs_calls": RHS_CALLS,
        "wall_solve_s": wall_solve,
    }
    if args.reference:
        with open(args.reference) as f:
            ref = json.load(f)
        result["ref"] = {k: ref[k] for k in ("method", "rtol", "atol")}
        result["ref_diff"] = {t: max(abs(errors[t][i] - ref["e"][t][i]) for i in range(2))
                              for t in errors}
        result["ref_diff_max"] = max(result["ref_diff"].values())
    result.update({
        "wall_total_s": time.perf_counter() - T_START,
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "scipy": __import__("scipy").__version__,
    })
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
