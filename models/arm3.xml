<!--
  armsim: the 3-DOF waist/shoulder/elbow arm of Farrokhi & Mazdarani (tables 2-4),
  driven by armature-controlled DC servomotors through gearboxes.

  Geometry (DH table 2, read as d1 = l1, a2 = l2, a3 = l3; see docs/paper-readings.md):
    waist axis = world z; shoulder at height l1 = 0.1 m; upper arm l2 = 0.418 m; forearm l3 = 0.165 m.
    q2 is measured up from the horizontal plane, q3 relative to the upper arm; both axes are -y of
    the rotating waist frame so that positive angles raise the arm, as in the DH convention.
  Masses 12.6 / 10.1 / 2.4 kg (table 3); inertias are those of a solid cylinder (waist) and of
  solid rods (links 2 and 3) of the radii of the visual geoms.

  Motors (table 4): <general> actuators with gaintype/biastype "user". The motor callbacks
  (src/arm/motor.cc) read every parameter from gainprm = [Ra, KE, KT, Bm, kind]:
    Ra armature resistance (ohm), KE back-EMF constant (V s/rad), KT torque constant (N m/A),
    Bm motor-shaft viscous damping (N m s/rad), kind = 1 (armature DC motor, inductance neglected).
  The gear ratio n is the actuator gear (motor shaft turns n times per joint turn), and the motor
  inertia reflected to the joint, Jm n^2, is the joint armature. Jm = 0.51 kg cm^2 = 5.1e-5 kg m^2.
  Friction (eq. 2): Fv = joint damping (N m s/rad), Fd = joint frictionloss (N m); values are ours
  (the paper gives none): Fv about 0.3 % (joints 1-2) and 1.6 % (joint 3) of the motor's own damping, Fd about 0.3 % of the stall torque at 12 V.

  Integration: MuJoCo's semi-implicit Euler at 1 ms. The motors' mechanical time constant on joints
  1-2 is only (0.51 + link) / 317.6 ~ 2 ms, so millisecond transients are approximate; at the
  controllers' time scales (1 ms CTC, 0.2 s NMPC) RK4 changes the states by ~1e-4 rad over 20 s
  and costs 4x (12 vs 3 us per step here). The closed-form motor tests use a 10 us step.

  Mechanical stops (joint ranges): waist +-170 deg, shoulder -45..120 deg, elbow -160..60 deg. The
  scenes stay far from them; the open-loop training excitation of eq. (13) does not, and without
  stops it would wind the elbow through dozens of turns.

  The payload body at the end-effector starts massless; scenes set its mass at run time.
-->
<mujoco model="arm3">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <!-- No contacts: the arm's geoms are visual only (contype 0); skipping collision detection
       altogether halves the cost of a step. -->
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <!-- A 3-DOF arm has no contacts and three friction constraints: the defaults (njmax 500) make every mjData 3 MB and cost ~10 ms of page faults each. -->
  <size nstack="50000" njmax="30" nconmax="10"/>

  <visual>
    <global offwidth="1920" offheight="1080"/>
    <quality shadowsize="2048"/>
  </visual>

  <default>
    <geom contype="0" conaffinity="0"/>
    <joint limited="false"/>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".15 .17 .2" rgb2=".22 .24 .28" width="300" height="300"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance=".1"/>
    <material name="link" rgba=".75 .78 .82 1"/>
    <material name="joint" rgba=".25 .3 .4 1"/>
  </asset>

  <worldbody>
    <light pos="0.3 -0.6 1.5" dir="-0.2 0.4 -1" directional="true"/>
    <geom name="floor" type="plane" size="1 1 0.01" pos="0 0 -0.02" material="grid"/>
    <camera name="front" pos="0.35 -1.05 0.55" xyaxes="1 0 0 0 0.42 0.91"/>
    <camera name="oblique" pos="1.05 -0.75 0.75" xyaxes="0.58 0.81 0 -0.42 0.3 0.86"/>

    <body name="waist" pos="0 0 0">
      <joint name="waist" type="hinge" axis="0 0 1" limited="true" range="-2.967 2.967" damping="1.0" frictionloss="0.3" armature="0.51"/>
      <inertial pos="0 0 0.05" mass="12.6" diaginertia="0.0307 0.0307 0.0403"/>
      <geom type="cylinder" size="0.08 0.05" pos="0 0 0.05" material="joint"/>

      <body name="upper_arm" pos="0 0 0.1">
        <joint name="shoulder" type="hinge" axis="0 -1 0" limited="true" range="-0.785 2.094" damping="1.0" frictionloss="0.3" armature="0.51"/>
        <inertial pos="0.209 0 0" mass="10.1" diaginertia="0.00808 0.1511 0.1511"/>
        <geom type="capsule" fromto="0 0 0 0.418 0 0" size="0.04" material="link"/>

        <body name="forearm" pos="0.418 0 0">
          <joint name="elbow" type="hinge" axis="0 -1 0" limited="true" range="-2.793 1.047" damping="0.05" frictionloss="0.03" armature="0.0051"/>
          <inertial pos="0.0825 0 0" mass="2.4" diaginertia="0.00108 0.005985 0.005985"/>
          <geom type="capsule" fromto="0 0 0 0.165 0 0" size="0.03" material="link"/>
          <site name="ee" pos="0.165 0 0" size="0.012" rgba="1 .5 .1 1"/>

          <body name="payload" pos="0.165 0 0">
            <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
            <geom name="payload" type="sphere" size="0.045" rgba=".85 .2 .2 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="waist_motor" joint="waist" gear="100" ctrllimited="true" ctrlrange="-12 12"
             gaintype="user" biastype="user" gainprm="5.3 0.28 0.48 64e-4 1"/>
    <general name="shoulder_motor" joint="shoulder" gear="100" ctrllimited="true" ctrlrange="-12 12"
             gaintype="user" biastype="user" gainprm="5.3 0.28 0.48 64e-4 1"/>
    <general name="elbow_motor" joint="elbow" gear="10" ctrllimited="true" ctrlrange="-12 12"
             gaintype="user" biastype="user" gainprm="5.3 0.28 0.48 64e-4 1"/>
  </actuator>
</mujoco>
