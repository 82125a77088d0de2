<!-- 3-link Swimmer (SPEC §2.1), written for snn4hrl.
     Viscous fluid (density 4000, viscosity 0.1), Euler at 1 ms; 50 substeps per env step.
     Robot geoms never collide (contype = conaffinity = 0, MuJoCo 3 has no "predefined"
     collisions); tasks add explicit <contact><pair> elements where collisions must happen. -->
<mujoco model="swimmer">
  <compiler angle="degree" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" density="4000" viscosity="0.1" iterations="1000">
    <flag warmstart="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0" density="1000" rgba="0.8 0.6 0.4 1"/>
    <joint armature="0" damping="0" stiffness="0"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" pos="0 0 -0.1" size="40 40 0.1" rgba="0.8 0.9 0.8 1"/>
    <body name="torso" pos="0 0 0">
      <geom name="torso_geom" type="capsule" fromto="1.5 0 0 0.5 0 0" size="0.1"/>
      <joint name="slider1" type="slide" axis="1 0 0" pos="0 0 0"/>
      <joint name="slider2" type="slide" axis="0 1 0" pos="0 0 0"/>
      <joint name="rot" type="hinge" axis="0 0 1" pos="0 0 0"/>
      <body name="mid" pos="0.5 0 0">
        <geom name="mid_geom" type="capsule" fromto="0 0 0 -1 0 0" size="0.1"/>
        <joint name="rot2" type="hinge" axis="0 0 1" pos="0 0 0" range="-100 100"/>
        <body name="back" pos="-1 0 0">
          <geom name="back_geom" type="capsule" fromto="0 0 0 -1 0 0" size="0.1"/>
          <joint name="rot3" type="hinge" axis="0 0 1" pos="0 0 0" range="-100 100"/>
        </body>
      </body>
    </body>
    <!--TASK_WORLDBODY-->
  </worldbody>
  <!--TASK_CONTACT-->
  <actuator>
    <motor joint="rot2" ctrlrange="-50 50" gear="1"/>
    <motor joint="rot3" ctrlrange="-50 50" gear="1"/>
  </actuator>
</mujoco>
