<mujoco model="two_link_arm">
  <!--
  robots/two_link_arm.urdf as MuJoCo 2.2.2's URDF importer writes it
  (fusestatic="false": every link a body of its own, named as in the
  URDF), plus what the URDF does not say and a real arm has: viscous
  joint damping [N m s/rad], the motors' reflected rotor inertia
  (armature) [kg m^2] and one torque-controlled motor per joint, its
  ctrlrange 30 and 10 N m (the URDF gives no effort limit). The capsules (one from each
  body to the next), the floor and the light are for drawing only: no
  contacts (contype 0), no mass. contrail takes the joints' names, the
  kinematics and the extras from this file; the links' inertial values
  are replaced by the true plant's parameters (see docs/mujoco.md).
-->
  <compiler angle="radian" autolimits="true" />
  <option timestep="0.001" integrator="RK4" />
  <visual>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.45 0.45 0.45" />
  </visual>
  <worldbody>
    <geom name="floor" type="plane" size="3 3 0.05" rgba="0.55 0.58 0.6 1" contype="0" conaffinity="0" />
    <light pos="0 0 4" dir="0 0 -1" directional="true" />
    <body name="base_link" pos="0 0 0">
      <body name="link1" pos="0 0 0">
        <inertial pos="0.5 0 0" quat="0.5 0.5 0.5 0.5" mass="1" diaginertia="0.0833 0.0833 0.001" />
        <joint name="joint1" pos="0 0 0" axis="0 -1 0" damping="0.5" armature="0.05" />
        <geom type="capsule" fromto="0 0 0 1 0 0" size="0.04" rgba="0.9 0.45 0.1 1" contype="0" conaffinity="0" mass="0" />
        <body name="link2" pos="1 0 0">
          <inertial pos="0.5 0 0" quat="0.5 0.5 0.5 0.5" mass="1" diaginertia="0.0833 0.0833 0.001" />
          <joint name="joint2" pos="0 0 0" axis="0 -1 0" damping="0.3" armature="0.05" />
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="motor_1" joint="joint1" gear="1" ctrllimited="true" ctrlrange="-30 30" />
    <motor name="motor_2" joint="joint2" gear="1" ctrllimited="true" ctrlrange="-10 10" />
  </actuator>
</mujoco>
