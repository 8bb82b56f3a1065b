# A reference and a disturbance given as expressions, on the paper's cart
# with pendulum, tracked by the dual CBR controller (Theorem 2) and by the
# linear special case (Theorem 3, N frozen at N(qr): an approximation here).
name: expression_reference

model:
  type: cart_pendulum
  parameters: {M: 10, m: 1, l: 1, g: 9.8}

plant:
  parameters: {M: 10.5, m: 1.05, l: 0.95}
  disturbance:
    # Variables: t, q1..qn, dq1..dqn.
    - type: expression
      F: ["0.5 * sin(2 * t)", "0.1 * dq2"]

# Admissible values (for Monte Carlo and the certificate's region check).
uncertainty:
  M: [10, 11]
  m: [1.0, 1.1]
  l: [0.9, 1.0]

# Expressions in t; dq must be d/dt q and ddq d/dt dq (checked at load).
reference:
  type: expression
  q:   ["0.5 * sin(t)", "1.5 + 0.3 * sin(2 * t)"]
  dq:  ["0.5 * cos(t)", "0.6 * cos(2 * t)"]
  ddq: ["-0.5 * sin(t)", "-1.2 * sin(2 * t)"]

initial_state:
  q: [0.2, 1.4]
  dq: [0, 0]

simulation:
  horizon: 8
  integrator: dopri5
  rtol: 1.0e-8
  atol: 1.0e-10
  output_dt: 1.0e-3

controllers:
  - name: dual
    type: cbr_dual
    W: {w11: 1.0, w12: -0.5, w22: 1.0}
    beta: 1.0
    T: 400
    eps: 4
    geodesic: {steps: 10, rule: euler}
  - name: linear
    type: cbr_linear
    J: 400
    P: 400
    Ph: 0
    eps: 4
