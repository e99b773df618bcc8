<!-- A scene of your own: any MJCF world with a floor (mjrotor run h6 --scene examples/my_world.xml).
     Name the bodies: a collision names the body that was hit. -->
<mujoco model="my_world">
  <worldbody>
    <geom name="ground" type="plane" size="6 6 0.1" rgba="0.55 0.6 0.5 1"/>
    <site name="spawn" pos="0 0 0"/>
    <body name="box" pos="4 0 0.5"><geom type="box" size="0.5 0.5 0.5" rgba="0.7 0.5 0.3 1"/></body>
    <body name="post" pos="-3 3 1"><geom type="cylinder" size="0.1 1" rgba="0.4 0.4 0.45 1"/></body>
  </worldbody>
</mujoco>
