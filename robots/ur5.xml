<mujoco model="ur5">
  <!--
  robots/ur5.urdf as MuJoCo 2.2.2's URDF importer writes it
  (fusestatic="false": every link a body of its own, named as in the
  URDF), plus what the URDF does not say and a real arm has: viscous
  joint damping [N m s/rad], the motors' reflected rotor inertia
  (armature) [kg m^2] and one torque-controlled motor per joint, its
  ctrlrange the URDF's effort limit [N m]. The capsules (one from each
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
      <body name="shoulder_link" pos="0 0 0">
        <inertial pos="0 -0.00193 0.063549" mass="3.7" diaginertia="0.0149724 0.0149724 0.0104063" />
        <joint name="shoulder_pan_joint" pos="0 0 0" axis="0 0 1" range="-6.28319 6.28319" damping="0.5" armature="0.2" />
        <geom type="capsule" fromto="0 0 0 0 0 0.089159" size="0.04" rgba="0.9 0.45 0.1 1" contype="0" conaffinity="0" mass="0" />
        <body name="upper_arm_link" pos="0 0 0.089159" quat="0.707107 0.707107 0 0">
          <inertial pos="-0.2125 0 0.11336" quat="0.707107 0 0.707107 0" mass="8.393" diaginertia="0.133886 0.133886 0.0151074" />
          <joint name="shoulder_lift_joint" pos="0 0 0" axis="0 0 1" range="-6.28319 6.28319" damping="0.5" armature="0.2" />
          <geom type="capsule" fromto="0 0 0 -0.425 0 0" size="0.04" rgba="0.9 0.45 0.1 1" contype="0" conaffinity="0" mass="0" />
          <body name="forearm_link" pos="-0.425 0 0">
            <inertial pos="-0.27232 0 0.0265" quat="0.707107 0 0.707107 0" mass="2.275" diaginertia="0.0312168 0.0312168 0.004095" />
            <joint name="elbow_joint" pos="0 0 0" axis="0 0 1" range="-3.14159 3.14159" damping="0.5" armature="0.1" />
            <geom type="capsule" fromto="0 0 0 -0.39225 0 0" size="0.04" rgba="0.9 0.45 0.1 1" contype="0" conaffinity="0" mass="0" />
            <body name="wrist_1_link" pos="-0.39225 0 0">
              <inertial pos="0 -0.01634 0.10735" quat="0.5 0.5 -0.5 0.5" mass="1.219" diaginertia="0.0021942 0.00201389 0.00201389" />
              <joint name="wrist_1_joint" pos="0 0 0" axis="0 0 1" range="-6.28319 6.28319" damping="0.2" armature="0.05" />
              <geom type="capsule" fromto="0 0 0 0 0 0.10915" size="0.04" rgba="0.9 0.45 0.1 1" contype="0" conaffinity="0" mass="0" />
              <body name="wrist_2_link" pos="0 0 0.10915" quat="0.707107 0.707107 0 0">
                <inertial pos="0 0.01634 0.09285" quat="0.5 0.5 -0.5 0.5" mass="1.219" diaginertia="0.0021942 0.00183104 0.00183104" />
                <joint name="wrist_2_joint" pos="0 0 0" axis="0 0 1" range="-6.28319 6.28319" damping="0.2" armature="0.05" />
                <geom type="capsule" fromto="0 0 0 0 0 0.09465" size="0.04" rgba="0.9 0.45 0.1 1" contype="0" conaffinity="0" mass="0" />
                <body name="wrist_3_link" pos="0 0 0.09465" quat="0.707107 -0.707107 0 0">
                  <inertial pos="0 0 0.081141" quat="0.5 0.5 -0.5 0.5" mass="0.1879" diaginertia="0.000132117 8.06248e-05 8.06248e-05" />
                  <joint name="wrist_3_joint" pos="0 0 0" axis="0 0 1" range="-6.28319 6.28319" damping="0.2" armature="0.05" />
                  <geom type="capsule" fromto="0 0 0 0 0 0.0823" size="0.04" rgba="0.9 0.45 0.1 1" contype="0" conaffinity="0" mass="0" />
                  <body name="tool0" pos="0 0 0.0823" />
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="motor_1" joint="shoulder_pan_joint" gear="1" ctrllimited="true" ctrlrange="-150 150" />
    <motor name="motor_2" joint="shoulder_lift_joint" gear="1" ctrllimited="true" ctrlrange="-150 150" />
    <motor name="motor_3" joint="elbow_joint" gear="1" ctrllimited="true" ctrlrange="-150 150" />
    <motor name="motor_4" joint="wrist_1_joint" gear="1" ctrllimited="true" ctrlrange="-28 28" />
    <motor name="motor_5" joint="wrist_2_joint" gear="1" ctrllimited="true" ctrlrange="-28 28" />
    <motor name="motor_6" joint="wrist_3_joint" gear="1" ctrllimited="true" ctrlrange="-28 28" />
  </actuator>
</mujoco>
