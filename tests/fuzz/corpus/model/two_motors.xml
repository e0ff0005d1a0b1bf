
<mujoco model="arm3">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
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
    
  </actuator>
</mujoco>
