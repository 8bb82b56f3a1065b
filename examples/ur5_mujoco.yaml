# The UR5 (robots/ur5.urdf) on MuJoCo carrying a 2 kg tool the controllers do
# not know: robots/ur5.xml adds joint damping, armature and motors at the
# UR5's rated torques (150 N m for the shoulder and elbow, 28 N m for the
# wrists). MuJoCo steps at 1 ms (RK4), the controllers are sampled at 1 kHz.
# See docs/mujoco.md.
name: ur5_mujoco

model:
  type: urdf
  file: ../robots/ur5.urdf
  payload: {link: tool0, mass: 0, com: [0, 0, 0.05]}   # kg; m, in the flange's frame

plant:
  engine: mujoco
  file: ../robots/ur5.xml
  timestep: 1.0e-3
  parameters:
    payload.mass: 2                 # kg

uncertainty:
  payload.mass: [0, 3]

reference:
  type: sinusoid                    # rad, about a bent pose
  offset: [0, -1.2, 1.4, -1.8, -1.57, 0]
  sin: [0.5, 0.3, 0.4, 0.3, 0.4, 0.5]
  omega: [0.8, 1.0, 0.9, 1.1, 1.2, 1.0]

simulation:
  horizon: 10
  control_rate: 1000
  output_dt: 1.0e-2

metrics:
  settling_tolerance: 0.01
  contraction_stride: 0

controllers:
  - name: cbr
    type: cbr_direct
    J: 400
    P: 400
    eps: 4
    geodesic: {steps: 10, rule: midpoint}
  - name: computed_torque
    type: computed_torque
    Kp: 400
    Kd: 40
  - name: lbr
    type: lbr
    lambda: 10
    kappa: 20
    P: 20
    rho_E: -0.3
    eps_h: 0.05
    rho: auto
    safety_factor: 1.2
