<!--
  armsim test arm: six revolute joints of a UR5e's size (links 0.425 and 0.392 m, masses of its
  published table), for the redundancy tests (issue 26). Not a model of the UR5e's own kinematics:
  the shoulder, elbow and first wrist joint turn about -y, as planar2.xml's, so q = 0 stretches the
  arm along +x; the second wrist joint turns about its body's z, the last about the hand's own
  axis (x), and the `ee` site lies on that axis, so the last joint does not move the hand at all.
  Conventions as planar2.xml (models/README.md): one DC motor per joint (the paper's motor,
  gainprm = [Ra, KE, KT, Bm, 1]), gear 100 on joints 1-3 and 50 on 4-6, armature Jm n^2 with
  Jm = 5.1e-5 kg m^2, +-12 V. Inertias: solid rods of the link radii about their centres.
-->
<mujoco model="arm6">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0"/>
    <joint limited="false"/>
  </default>
  <worldbody>
    <light pos="0.3 -0.6 1.5" dir="-0.2 0.4 -1" directional="true"/>
    <geom name="floor" type="plane" size="1.5 1.5 0.01" pos="0 0 0"/>
    <camera name="front" pos="0.5 -2.0 0.6" xyaxes="1 0 0 0 0.2 0.98"/>
    <camera name="oblique" pos="1.8 -1.2 1.2" xyaxes="0.55 0.83 0 -0.4 0.27 0.88"/>
    <body name="base" pos="0 0 0.163">
      <joint name="waist" type="hinge" axis="0 0 1" limited="true" range="-2.967 2.967" damping="0.2" frictionloss="0.3" armature="0.51"/>
      <inertial pos="0 0 0" mass="3.7" diaginertia="0.0104 0.0104 0.0067"/>
      <geom type="cylinder" fromto="0 0 -0.163 0 0 0" size="0.06"/>
      <body name="upper_arm" pos="0 0 0">
        <joint name="shoulder" type="hinge" axis="0 -1 0" limited="true" range="-0.5236 3.1416" damping="0.2" frictionloss="0.3" armature="0.51"/>
        <inertial pos="0.2125 0 0" mass="8.393" diaginertia="0.0151 0.1339 0.1339"/>
        <geom type="capsule" fromto="0 0 0 0.425 0 0" size="0.06"/>
        <body name="forearm" pos="0.425 0 0">
          <joint name="elbow" type="hinge" axis="0 -1 0" limited="true" range="-2.7925 2.7925" damping="0.1" frictionloss="0.2" armature="0.51"/>
          <inertial pos="0.196 0 0" mass="2.275" diaginertia="0.0018 0.0301 0.0301"/>
          <geom type="capsule" fromto="0 0 0 0.392 0 0" size="0.04"/>
          <body name="wrist1" pos="0.392 0 0">
            <joint name="wrist_1" type="hinge" axis="0 -1 0" limited="true" range="-2.967 2.967" damping="0.05" frictionloss="0.1" armature="0.1275"/>
            <inertial pos="0.05 0 0" mass="1.219" diaginertia="0.0010 0.0015 0.0015"/>
            <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.04"/>
            <body name="wrist2" pos="0.1 0 0">
              <joint name="wrist_2" type="hinge" axis="0 0 1" limited="true" range="-2.967 2.967" damping="0.05" frictionloss="0.1" armature="0.1275"/>
              <inertial pos="0.05 0 0" mass="1.219" diaginertia="0.0010 0.0015 0.0015"/>
              <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.04"/>
              <body name="wrist3" pos="0.1 0 0">
                <joint name="wrist_3" type="hinge" axis="1 0 0" limited="true" range="-6.1087 6.1087" damping="0.05" frictionloss="0.1" armature="0.1275"/>
                <inertial pos="0.04 0 0" mass="0.1879" diaginertia="0.0001 0.0001 0.0001"/>
                <geom type="cylinder" fromto="0 0 0 0.08 0 0" size="0.035"/>
                <site name="ee" pos="0.08 0 0" size="0.012"/>
                <body name="payload" pos="0.08 0 0">
                  <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
                  <geom name="payload" type="sphere" size="0.04" rgba=".85 .2 .2 0"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <general name="waist_motor" joint="waist" gear="100" ctrllimited="true" ctrlrange="-12 12" gaintype="user" biastype="user" gainprm="5.3 0.28 0.48 64e-4 1"/>
    <general name="shoulder_motor" joint="shoulder" gear="100" ctrllimited="true" ctrlrange="-12 12" gaintype="user" biastype="user" gainprm="5.3 0.28 0.48 64e-4 1"/>
    <general name="elbow_motor" joint="elbow" gear="100" ctrllimited="true" ctrlrange="-12 12" gaintype="user" biastype="user" gainprm="5.3 0.28 0.48 64e-4 1"/>
    <general name="wrist_1_motor" joint="wrist_1" gear="50" ctrllimited="true" ctrlrange="-12 12" gaintype="user" biastype="user" gainprm="5.3 0.28 0.48 64e-4 1"/>
    <general name="wrist_2_motor" joint="wrist_2" gear="50" ctrllimited="true" ctrlrange="-12 12" gaintype="user" biastype="user" gainprm="5.3 0.28 0.48 64e-4 1"/>
    <general name="wrist_3_motor" joint="wrist_3" gear="50" ctrllimited="true" ctrlrange="-12 12" gaintype="user" biastype="user" gainprm="5.3 0.28 0.48 64e-4 1"/>
  </actuator>
</mujoco>
