<!-- An outdoor obstacle field for mjrotor: a 60 m x 60 m meadow with trees (a trunk and a crown each), rocks,
     a shed with a sloped (mesh) roof, a gate of two posts and a bar, and a mesh ramp. Every obstacle is a
     named body, so that a collision event names what was hit. Spawn sites: "spawn" (the south end of the
     field, facing north, +y) and "gate" (in front of the gate, facing it). A site marks where the
     scenario's origin goes. Contacts are on; mjrotor sets the timestep, integrator and gravity. -->
<mujoco model="field">
  <compiler angle="degree"/>
  <visual><global offwidth="1280" offheight="720"/></visual>
  <asset>
    <texture name="grass" type="2d" builtin="checker" rgb1="0.42 0.58 0.32" rgb2="0.38 0.54 0.29" width="512" height="512"/>
    <material name="grass" texture="grass" texrepeat="30 30"/>
    <!-- a triangular prism (a ramp), 2 m x 1 m x 0.6 m, given by its vertices -->
    <mesh name="ramp" vertex="0 0 0  2 0 0  0 1 0  2 1 0  0 0 0.6  0 1 0.6"/>
    <!-- a gable roof, 3 m x 2.4 m, 0.8 m high -->
    <mesh name="roof" vertex="-1.6 -1.3 0  1.6 -1.3 0  -1.6 1.3 0  1.6 1.3 0  -1.6 0 0.8  1.6 0 0.8"/>
  </asset>
  <default>
    <default class="trunk"><geom type="cylinder" rgba="0.45 0.32 0.2 1"/></default>
    <default class="crown"><geom type="sphere" rgba="0.2 0.45 0.18 0.9"/></default>
    <default class="rock"><geom type="box" rgba="0.5 0.5 0.5 1"/></default>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 30" dir="0.3 0.2 -1" directional="true"/>
    <geom name="ground" type="plane" size="30 30 0.1" material="grass" rgba="0.4 0.56 0.3 1"/>
    <body name="tree_1" pos="3 6 0"><geom class="trunk" size="0.15 1.5" pos="0 0 1.5"/><geom class="crown" size="1.2" pos="0 0 3.6"/></body>
    <body name="tree_2" pos="-4 9 0"><geom class="trunk" size="0.2 2" pos="0 0 2"/><geom class="crown" size="1.5" pos="0 0 4.6"/></body>
    <body name="tree_3" pos="6 14 0"><geom class="trunk" size="0.15 1.5" pos="0 0 1.5"/><geom class="crown" size="1.1" pos="0 0 3.5"/></body>
    <body name="tree_4" pos="-2 17 0"><geom class="trunk" size="0.18 1.8" pos="0 0 1.8"/><geom class="crown" size="1.3" pos="0 0 4.1"/></body>
    <body name="rock_1" pos="1 3 0.25" euler="0 0 20"><geom class="rock" size="0.5 0.4 0.25"/></body>
    <body name="rock_2" pos="-3 4 0.4" euler="0 0 -35"><geom class="rock" size="0.6 0.5 0.4"/></body>
    <body name="gate" pos="0 11 0">
      <geom name="gate_post_left" type="box" size="0.1 0.1 1.5" pos="-1.2 0 1.5" rgba="0.7 0.7 0.72 1"/>
      <geom name="gate_post_right" type="box" size="0.1 0.1 1.5" pos="1.2 0 1.5" rgba="0.7 0.7 0.72 1"/>
      <geom name="gate_bar" type="box" size="1.3 0.1 0.1" pos="0 0 3.1" rgba="0.9 0.5 0.1 1"/>
    </body>
    <body name="shed" pos="8 2 0">
      <geom name="shed_walls" type="box" size="1.5 1.2 1.2" pos="0 0 1.2" rgba="0.65 0.55 0.45 1"/>
      <geom name="shed_roof" type="mesh" mesh="roof" pos="0 0 2.4" rgba="0.55 0.2 0.15 1"/>
    </body>
    <body name="ramp" pos="-7 12 0"><geom name="ramp_surface" type="mesh" mesh="ramp" rgba="0.6 0.6 0.5 1"/></body>
    <site name="spawn" pos="0 0 0" euler="0 0 90" size="0.05"/>
    <site name="gate" pos="0 8 0" euler="0 0 90" size="0.05"/>
  </worldbody>
</mujoco>
