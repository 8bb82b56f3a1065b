# The 7-joint arm of examples/iiwa14_payload.yaml with MuJoCo as the true
# plant: robots/iiwa14.xml adds what contrail's plant does not have and a real
# arm does: joint damping, the motors' rotor inertia (armature) and the rated
# torque of each motor (input saturation). The controllers are built from the
# nominal URDF model and know none of it, nor the 3 kg payload at the flange.
# MuJoCo integrates at 1 ms (RK4) and the controllers are sampled at 1 kHz,
# their input held over each step. See docs/mujoco.md.
name: iiwa14_mujoco

model:
  type: urdf
  file: ../robots/iiwa14.urdf
  payload: {link: iiwa_link_ee, mass: 0, com: [0, 0, 0.05]}   # kg; m, in the flange's frame

plant:
  engine: mujoco
  file: ../robots/iiwa14.xml
  timestep: 1.0e-3                  # s: MuJoCo's step, and the control period
  integrator: rk4
  parameters:
    payload.mass: 3                 # kg: the payload the controllers do not know

uncertainty:
  payload.mass: [0, 5]

reference:
  type: sinusoid                    # rad, about a bent pose
  offset: [0, 0.6, 0, -1.2, 0, 0.8, 0]
  sin: [0.5, 0.3, 0.4, 0.3, 0.5, 0.4, 0.6]
  omega: [0.8, 1.0, 0.9, 1.1, 1.2, 1.0, 1.3]

simulation:
  horizon: 10
  control_rate: 1000                # Hz: one controller sample per MuJoCo step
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
