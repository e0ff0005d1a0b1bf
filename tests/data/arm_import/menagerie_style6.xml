<!-- A published-style 6-joint arm (the MuJoCo Menagerie's conventions), written for armsim's import
     tests: position servos set through default classes (kp, forcerange), a visual mesh whose file is
     not shipped, collision capsules in geom group 3, MuJoCo's default 2 ms timestep and servo-sized
     joint damping. -->
<mujoco model="six_joint_servo_arm">
  <compiler angle="radian" meshdir="assets" autolimits="true"/>
  <option timestep="0.002"/>
  <default>
    <default class="arm">
      <joint axis="0 1 0" damping="200" armature="0.1" range="-2.8 2.8"/>
      <position kp="2000" forcerange="-150 150" ctrlrange="-2.8 2.8"/>
      <default class="wrist">
        <joint damping="20"/>
        <position kp="500" forcerange="-28 28"/>
      </default>
      <default class="visual">
        <geom type="mesh" contype="0" conaffinity="0" group="2"/>
      </default>
      <default class="collision">
        <geom type="capsule" group="3"/>
      </default>
    </default>
  </default>
  <asset>
    <mesh name="base_mesh" file="base.stl"/>
  </asset>
  <worldbody>
    <body name="base" childclass="arm">
      <geom class="visual" mesh="base_mesh"/>
      <geom class="collision" size="0.06" fromto="0 0 0 0 0 0.1"/>
      <body name="shoulder_link" pos="0 0 0.15">
        <inertial pos="0 0 0.05" mass="3.0" diaginertia="0.01 0.01 0.008"/>
        <joint name="shoulder_pan" axis="0 0 1"/>
        <geom class="collision" size="0.055" fromto="0 0 0 0 0 0.1"/>
        <body name="upper_arm_link" pos="0 0.1 0.1">
          <inertial pos="0.2 0 0" mass="5.0" diaginertia="0.01 0.07 0.07"/>
          <joint name="shoulder_lift" range="-3.1 0.3"/>
          <geom class="collision" size="0.05" fromto="0 0 0 0.4 0 0"/>
          <body name="forearm_link" pos="0.4 -0.09 0">
            <inertial pos="0.18 0 0" mass="2.0" diaginertia="0.004 0.025 0.025"/>
            <joint name="elbow"/>
            <geom class="collision" size="0.04" fromto="0 0 0 0.36 0 0"/>
            <body name="wrist_1_link" pos="0.36 0 0" childclass="wrist">
              <inertial pos="0 0.05 0" mass="0.8" diaginertia="0.001 0.001 0.001"/>
              <joint name="wrist_1"/>
              <geom class="collision" size="0.035" fromto="0 0 0 0 0.09 0"/>
              <body name="wrist_2_link" pos="0 0.09 0">
                <inertial pos="0 0 0.04" mass="0.8" diaginertia="0.001 0.001 0.001"/>
                <joint name="wrist_2" axis="0 0 1"/>
                <geom class="collision" size="0.035" fromto="0 0 0 0 0 0.09"/>
                <body name="wrist_3_link" pos="0 0 0.09">
                  <inertial pos="0 0.03 0" mass="0.3" diaginertia="0.0003 0.0003 0.0003"/>
                  <joint name="wrist_3"/>
                  <geom class="collision" size="0.03" fromto="0 0 0 0 0.07 0"/>
                  <site name="attachment_site" pos="0 0.08 0"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position class="arm" name="shoulder_pan" joint="shoulder_pan"/>
    <position class="arm" name="shoulder_lift" joint="shoulder_lift" ctrlrange="-3.1 0.3"/>
    <position class="arm" name="elbow" joint="elbow"/>
    <position class="wrist" name="wrist_1" joint="wrist_1"/>
    <position class="wrist" name="wrist_2" joint="wrist_2"/>
    <position class="wrist" name="wrist_3" joint="wrist_3"/>
  </actuator>
</mujoco>
