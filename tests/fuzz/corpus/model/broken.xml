<!--
  armsim: the 3-DOF waist/shoulder/elbow arm of Farrokhi & Mazdarani (tables 2-4),
  driven by armature-controlled DC servomotors through gearboxes.

  Geometry (DH table 2, read as d1 = l1, a2 = l2, a3 = l3; see README "Readings of the paper"):
    waist axis = world z; shoulder at height l1 = 0.1 m; upper arm l2 = 0.418 m; forearm l3 = 0.165 m.
    q2 is measured up from the horizontal plane, q3 relative to the upper arm; both axes are -y of
    the rotating waist frame so that positive angles raise the arm, as in the DH convention.
  Masses 12.6 / 10.1 / 2.4 kg (table 3); inertias are those of a solid cylinder (waist) and of
  solid rods (links 2 and 3) of the radii of the visual geoms.

  Motors (table 4): <general> actuators with gaintype/biastype "user". The motor callbacks
  (src/motor.cc) read every parameter from gainprm = [Ra, KE, KT, Bm, kind]:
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
  