<mujoco model="iiwa14">
  <!--
  robots/iiwa14.urdf as MuJoCo 2.2.2's URDF importer writes it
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
    <body name="iiwa_base" pos="0 0 0">
      <body name="iiwa_link_0" pos="0 0 0">
        <inertial pos="-0.012822 0 0.071507" quat="0 0.732379 0 0.680897" mass="7.05038" diaginertia="0.0431655 0.039697 0.0311625" />
        <geom type="capsule" fromto="0 0 0 0 0 0.1475" size="0.04" rgba="0.9 0.45 0.1 1" contype="0" conaffinity="0" mass="0" />
        <body name="iiwa_link_1" pos="0 0 0.1475">
          <inertial pos="0 -0.033795 0.132404" quat="0.702841 0.0775502 -0.0775502 0.702841" mass="5.28953" diaginertia="0.0442546 0.042462 0.0144534" />
          <joint name="iiwa_joint_1" pos="0 0 0" axis="0 0 1" range="-2.96706 2.96706" damping="0.5" armature="0.3" />
          <geom type="capsule" fromto="0 0 0 0 0 0.2125" size="0.04" rgba="0.9 0.45 0.1 1" contype="0" conaffinity="0" mass="0" />
          <body name="iiwa_link_2" pos="0 0 0.2125" quat="0 0 0.707107 0.707107">
            <inertial pos="-0.000136 0.076322 0.037548" quat="-0.437502 0.561742 0.55332 0.43229" mass="5.68889" diaginertia="0.0565016 0.0551818 0.0140045" />
            <joint name="iiwa_joint_2" pos="0 0 0" axis="0 0 1" range="-2.0944 2.0944" damping="0.5" armature="0.3" />
            <geom type="capsule" fromto="0 0 0 0 0.228 0" size="0.04" rgba="0.9 0.45 0.1 1" contype="0" conaffinity="0" mass="0" />
            <body name="iiwa_link_3" pos="0 0.228 0" quat="0 0 0.707107 0.707107">
              <inertial pos="0 0.034913 0.123108" quat="0.700834 -0.0939782 0.0939782 0.700834" mass="3.46124" diaginertia="0.0217801 0.02172 0.00665093" />
              <joint name="iiwa_joint_3" pos="0 0 0" axis="0 0 1" range="-2.96706 2.96706" damping="0.5" armature="0.2" />
              <geom type="capsule" fromto="0 0 0 0 0 0.192" size="0.04" rgba="0.9 0.45 0.1 1" contype="0" conaffinity="0" mass="0" />
              <body name="iiwa_link_4" pos="0 0 0.192" quat="0.707107 0.707107 0 0">
                <inertial pos="0 0.086944 0.029293" quat="0.60882 -0.793309 0 0" mass="4.123" diaginertia="0.03241 0.0323706 0.00827036" />
                <joint name="iiwa_joint_4" pos="0 0 0" axis="0 0 1" range="-2.0944 2.0944" damping="0.5" armature="0.2" />
                <geom type="capsule" fromto="0 0 0 0 0.2075 0" size="0.04" rgba="0.9 0.45 0.1 1" contype="0" conaffinity="0" mass="0" />
                <body name="iiwa_link_5" pos="0 0.2075 0" quat="0 0 0.707107 0.707107">
                  <inertial pos="0 0.029824 0.076267" quat="-0.683305 0.181919 0.181919 0.683305" mass="1.56376" diaginertia="0.0089412 0.008677 0.0022908" />
                  <joint name="iiwa_joint_5" pos="0 0 0" axis="0 0 1" range="-2.96706 2.96706" damping="0.2" armature="0.1" />
                  <geom type="capsule" fromto="0 0 0 0 0 0.1925" size="0.04" rgba="0.9 0.45 0.1 1" contype="0" conaffinity="0" mass="0" />
                  <body name="iiwa_link_6" pos="0 0 0.1925" quat="0.707107 0.707107 0 0">
                    <inertial pos="0 0.00495 0.00032" quat="0 0 0.754592 0.656194" mass="2.45788" diaginertia="0.007227 0.00700258 0.00468942" />
                    <joint name="iiwa_joint_6" pos="0 0 0" axis="0 0 1" range="-2.0944 2.0944" damping="0.1" armature="0.05" />
                    <geom type="capsule" fromto="0 0 0 0 0.091 0" size="0.04" rgba="0.9 0.45 0.1 1" contype="0" conaffinity="0" mass="0" />
                    <body name="iiwa_link_7" pos="0 0.091 0" quat="0 0 0.707107 0.707107">
                      <inertial pos="3e-06 -2e-06 0.013782" quat="0.5 0.5 -0.5 0.5" mass="0.265331" diaginertia="0.000306 0.000175 0.000175" />
                      <joint name="iiwa_joint_7" pos="0 0 0" axis="0 0 1" range="-3.05433 3.05433" damping="0.1" armature="0.05" />
                      <geom type="capsule" fromto="0 0 0 0 0 0.035" size="0.04" rgba="0.9 0.45 0.1 1" contype="0" conaffinity="0" mass="0" />
                      <body name="iiwa_link_ee" pos="0 0 0.035">
                        <inertial pos="0 0 0.005" quat="0.5 0.5 -0.5 0.5" mass="0.1" diaginertia="8e-05 4.08333e-05 4.08333e-05" />
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="motor_1" joint="iiwa_joint_1" gear="1" ctrllimited="true" ctrlrange="-320 320" />
    <motor name="motor_2" joint="iiwa_joint_2" gear="1" ctrllimited="true" ctrlrange="-320 320" />
    <motor name="motor_3" joint="iiwa_joint_3" gear="1" ctrllimited="true" ctrlrange="-176 176" />
    <motor name="motor_4" joint="iiwa_joint_4" gear="1" ctrllimited="true" ctrlrange="-176 176" />
    <motor name="motor_5" joint="iiwa_joint_5" gear="1" ctrllimited="true" ctrlrange="-110 110" />
    <motor name="motor_6" joint="iiwa_joint_6" gear="1" ctrllimited="true" ctrlrange="-40 40" />
    <motor name="motor_7" joint="iiwa_joint_7" gear="1" ctrllimited="true" ctrlrange="-40 40" />
  </actuator>
</mujoco>
