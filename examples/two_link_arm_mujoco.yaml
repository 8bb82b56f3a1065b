# The two-link arm (robots/two_link_arm.urdf) on MuJoCo: robots/two_link_arm.xml
# adds joint damping, armature and two motors of 30 and 10 N m, which the
# controllers, built from the nominal URDF, know nothing of; the second link
# is also 30% heavier than they think. The arm starts off the reference, so
# CBR's large initial input (the paper's own caveat) meets the motors' limits:
# summary.json's engine block counts the saturated steps. MuJoCo steps at 1 ms
# (RK4), the controllers are sampled at 1 kHz. See docs/mujoco.md.
name: two_link_arm_mujoco

model:
  type: urdf
  file: ../robots/two_link_arm.urdf

plant:
  engine: mujoco
  file: ../robots/two_link_arm.xml
  timestep: 1.0e-3
  parameters:
    links.link2.mass: 1.3           # kg (nominal 1)

uncertainty:
  links.link2.mass: [1.0, 1.5]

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
  control_rate: 1000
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
