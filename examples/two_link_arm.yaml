# Model B: a planar two-link arm moving point to point (minimum-jerk profile)
# under viscous and Coulomb friction that the nominal model does not know.
# Compares the direct CBR controller with computed torque.
name: two_link_arm

model:
  type: two_link_arm
  parameters:
    m1: 1.0      # kg
    m2: 1.0
    l1: 1.0      # m
    l2: 1.0
    lc1: 0.5     # m, joint to centre of mass
    lc2: 0.5
    I1: 0.0833   # kg m^2, about the centre of mass
    I2: 0.0833
    g: 9.81      # m/s^2

plant:
  parameters:
    m2: 1.3      # a payload the controller does not know about
    I2: 0.1
  disturbance:
    - type: friction
      viscous: [0.5, 0.3]      # N m s/rad
      coulomb: [0.2, 0.1]      # N m
      smoothing_velocity: 0.01 # rad/s

uncertainty:
  m2: [1.0, 1.5]
  I2: [0.08, 0.12]

reference:
  type: point_to_point
  from: [0, 0]
  to: [1.0, -0.5]    # rad
  t0: 0.5            # s
  t1: 2.5

initial_state:
  q: [0.1, -0.1]
  dq: [0, 0]

simulation:
  horizon: 5
  integrator: dopri5
  rtol: 1.0e-8
  atol: 1.0e-10
  output_dt: 1.0e-3

controllers:
  - name: cbr
    type: cbr_direct
    J: 100
    P: 100
    eps: 2
    geodesic: {steps: 10, rule: midpoint}
  - name: computed_torque
    type: computed_torque
    Kp: 100
    Kd: 20
