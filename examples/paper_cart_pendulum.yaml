# The paper's example (Zhang, He et al., IEEE Access 8, 2020, Section V):
# a vehicle carrying an inverted pendulum, tracked by the direct CBR
# controller of Theorem 1, integrated along the geodesic (24), and by the
# Lyapunov-based robust baseline (LBR) the paper compares it with.
# This file is also the built-in default scenario of `contrail`.
# Format: docs/scenario-format.md.
name: paper_cart_pendulum

# Nominal model (4), what the controller knows. q = [chi, theta]:
# cart position [m], pendulum angle from the horizontal [rad].
model:
  type: cart_pendulum
  parameters: {M: 10, m: 1, l: 1, g: 9.8}   # kg, kg, m, m/s^2
  R: identity

# True plant (5), what the simulator integrates: the middle of the paper's
# ranges, with a time-varying gravity.
plant:
  parameters:
    M: 11
    m: 1.1
    l: 0.9
    g: "9.8 + sin(t)"
  disturbance: []

# Admissible parameter values (used by LBR's automatic bounds and Monte Carlo).
uncertainty:
  M: [10, 12]
  l: [0.8, 1.0]
  m: 1.1
  g: "9.8 + sin(t)"

# qr = [sin t, 1.5 - cos t]
reference:
  type: sinusoid
  offset: [0, 1.5]
  sin: [1, 0]
  cos: [0, -1]
  omega: [1, 1]

initial_state:
  q: [2, 1]       # chi = 2 m, theta = 1 rad
  dq: [0.1, 0.1]

simulation:
  horizon: 10          # s
  integrator: cvode_bdf  # BDF: the loop is stiff; the fastest at this accuracy (bench/RESULTS.md)
  rtol: 1.0e-8
  atol: 1.0e-10
  output_dt: 1.0e-3    # s, output grid
  control_rate: 0      # Hz, 0: continuous control

metrics:
  settling_tolerance: 0.01
  contraction_stride: 10

controllers:
  - name: cbr
    type: cbr_direct
    J: 400             # 400 I
    P: 400
    eps: 4
    geodesic: {steps: 10, rule: euler}

  # The paper's LBR baseline (its reference [31]), docs/method.md §8. The paper
  # gives no LBR gains; these are chosen so that the comparison is like for
  # like (docs/paper-reproduction.md): lambda = 1 makes the servo constraint
  # converge at 1/s, the rate of CBR's slow closed-loop mode (~0.9/s with
  # J = P = 400, eps = 4); kappa = 20 makes beta_s converge within ~0.1 s;
  # rho_E = -0.3 holds along the run (min eig of sym(N^^-1 N) is ~0.8 here);
  # eps_h = 0.05 is the boundary layer; rho is computed at every step from
  # the uncertainty set above (its 4 vertices) with a 20% safety factor.
  - name: lbr
    type: lbr
    lambda: 1
    kappa: 20
    P: 1
    rho_E: -0.3
    eps_h: 0.05
    rho: auto
    safety_factor: 1.2
