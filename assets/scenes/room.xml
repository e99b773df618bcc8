<!-- An indoor room for mjrotor (any MJCF world works the same way: mjrotor run h6 --scene FILE.xml).

     8 m x 6 m, walls 2.5 m high (no ceiling, so that a recording sees in), a landing pad, a pillar, two
     crates, a table. Every obstacle is a named body, so that a collision event names what was hit.
     Spawn sites (mjrotor run h6 --scene room --spawn SITE): "spawn" on the landing pad, "corner" on the
     floor near the north-east corner. A site marks where the scenario's origin goes: a scenario that
     starts 1 m up (hover_hold, step_xyz ...) starts 1 m above the site. Contacts are on (MuJoCo's
     defaults); mjrotor sets the timestep, integrator and gravity from the airframe. -->
<mujoco model="room">
  <compiler angle="degree"/>
  <visual><global offwidth="1280" offheight="720"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.82 0.80" rgb2="0.74 0.74 0.72" width="512" height="512"/>
    <material name="floor" texture="grid" texrepeat="8 6" reflectance="0.05"/>
  </asset>
  <default>
    <default class="wall"><geom type="box" rgba="0.86 0.84 0.78 0.35"/></default>
    <default class="obstacle"><geom rgba="0.55 0.42 0.30 1"/></default>
  </default>
  <worldbody>
    <light name="ceiling" pos="0 0 6" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="4 3 0.05" material="floor" rgba="0.8 0.8 0.78 1"/>
    <body name="wall_north" pos="0 3.05 1.25"><geom class="wall" size="4.1 0.05 1.25"/></body>
    <body name="wall_south" pos="0 -3.05 1.25"><geom class="wall" size="4.1 0.05 1.25"/></body>
    <body name="wall_east" pos="4.05 0 1.25"><geom class="wall" size="0.05 3 1.25"/></body>
    <body name="wall_west" pos="-4.05 0 1.25"><geom class="wall" size="0.05 3 1.25"/></body>
    <body name="landing_pad" pos="0 0 0">
      <geom name="pad" type="cylinder" size="0.5 0.01" pos="0 0 0.01" rgba="0.2 0.45 0.25 1"/>
      <geom name="pad_mark" type="box" size="0.25 0.03 0.001" pos="0 0 0.021" rgba="0.95 0.95 0.95 1" contype="0" conaffinity="0"/>
      <site name="spawn" pos="0 0 0.02" size="0.02"/>
    </body>
    <body name="pillar" pos="1.8 1.0 1.25"><geom class="obstacle" type="cylinder" size="0.2 1.25" rgba="0.6 0.6 0.62 1"/></body>
    <body name="crate_1" pos="2.4 -1.6 0.3"><geom class="obstacle" type="box" size="0.3 0.3 0.3"/></body>
    <body name="crate_2" pos="2.4 -1.6 0.75" euler="0 0 25"><geom class="obstacle" type="box" size="0.2 0.2 0.15"/></body>
    <body name="table" pos="-2.2 1.8 0">
      <geom class="obstacle" type="box" size="0.6 0.4 0.02" pos="0 0 0.74"/>
      <geom class="obstacle" type="cylinder" size="0.03 0.36" pos="-0.55 -0.35 0.36"/>
      <geom class="obstacle" type="cylinder" size="0.03 0.36" pos="0.55 -0.35 0.36"/>
      <geom class="obstacle" type="cylinder" size="0.03 0.36" pos="-0.55 0.35 0.36"/>
      <geom class="obstacle" type="cylinder" size="0.03 0.36" pos="0.55 0.35 0.36"/>
    </body>
    <site name="corner" pos="3.2 2.2 0" euler="0 0 -135" size="0.02"/>
  </worldbody>
</mujoco>
