<mujoco model="quad_plus">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81" density="0" viscosity="0">
    <flag contact="disable"/>
  </option>
  <visual><global offwidth="1280" offheight="720"/></visual>
  <default>
    <geom contype="0" conaffinity="0" group="1" density="0"/>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>
    <body name="vehicle" pos="0 0 1">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="0.5" fullinertia="0.001109 0.001229 0.0022526 0 0 0"/>
      <geom name="hub" type="box" size="0.028125 0.022500000000000003 0.012" pos="0 0 0" rgba="0.18 0.18 0.2 1.0"/>
      <geom name="nose" type="box" size="0.005625000000000001 0.005625000000000001 0.006" pos="0.028125 0 0.014" rgba="0.95 0.75 0.1 1.0"/>
      <geom name="arm1" type="capsule" size="0.005" fromto="0 0 0 0 -0.1125 0" rgba="0.18 0.18 0.2 1.0"/>
      <geom name="motor1" type="cylinder" size="0.011 0.008" pos="0 -0.1125 -0.008" zaxis="0 0 1.0" rgba="0.55 0.55 0.58 1.0"/>
      <geom name="disc1" type="cylinder" size="0.07557203723931226 0.0015" pos="0 -0.1125 0.002" zaxis="0 0 1.0" rgba="0.22 0.47 0.86 0.55"/>
      <geom name="arm2" type="capsule" size="0.005" fromto="0 0 0 0 0.1125 0" rgba="0.18 0.18 0.2 1.0"/>
      <geom name="motor2" type="cylinder" size="0.011 0.008" pos="0 0.1125 -0.008" zaxis="0 0 1.0" rgba="0.55 0.55 0.58 1.0"/>
      <geom name="disc2" type="cylinder" size="0.07557203723931226 0.0015" pos="0 0.1125 0.002" zaxis="0 0 1.0" rgba="0.22 0.47 0.86 0.55"/>
      <geom name="arm3" type="capsule" size="0.005" fromto="0 0 0 0.1125 0 0" rgba="0.18 0.18 0.2 1.0"/>
      <geom name="motor3" type="cylinder" size="0.011 0.008" pos="0.1125 0 -0.008" zaxis="0 0 1.0" rgba="0.55 0.55 0.58 1.0"/>
      <geom name="disc3" type="cylinder" size="0.07557203723931226 0.0015" pos="0.1125 0 0.002" zaxis="0 0 1.0" rgba="0.86 0.3 0.24 0.55"/>
      <geom name="arm4" type="capsule" size="0.005" fromto="0 0 0 -0.1125 0 0" rgba="0.18 0.18 0.2 1.0"/>
      <geom name="motor4" type="cylinder" size="0.011 0.008" pos="-0.1125 0 -0.008" zaxis="0 0 1.0" rgba="0.55 0.55 0.58 1.0"/>
      <geom name="disc4" type="cylinder" size="0.07557203723931226 0.0015" pos="-0.1125 0 0.002" zaxis="0 0 1.0" rgba="0.86 0.3 0.24 0.55"/>
      <site name="rotor1" pos="0 -0.1125 0" zaxis="0 0 1.0" size="0.005" group="2"/>
      <site name="rotor2" pos="0 0.1125 0" zaxis="0 0 1.0" size="0.005" group="2"/>
      <site name="rotor3" pos="0.1125 0 0" zaxis="0 0 1.0" size="0.005" group="2"/>
      <site name="rotor4" pos="-0.1125 0 0" zaxis="0 0 1.0" size="0.005" group="2"/>
    </body>
  </worldbody>
  <actuator>
    <!-- mjrotor's motor lags w (first order, spin-up/spin-down constants); plain MuJoCo cannot say that:
         here it is approximated by MuJoCo's filter on w^2 with the mean time constant -->
    <general name="right" site="rotor1" gear="0 0 9.339520823768497e-07 0 0 -7.684860627233614e-09" ctrlrange="0 4840000.0" dyntype="filter" dynprm="0.02"/>
    <general name="left" site="rotor2" gear="0 0 9.339520823768497e-07 0 0 -7.684860627233614e-09" ctrlrange="0 4840000.0" dyntype="filter" dynprm="0.02"/>
    <general name="front" site="rotor3" gear="0 0 9.339520823768497e-07 0 0 7.684860627233614e-09" ctrlrange="0 4840000.0" dyntype="filter" dynprm="0.02"/>
    <general name="rear" site="rotor4" gear="0 0 9.339520823768497e-07 0 0 7.684860627233614e-09" ctrlrange="0 4840000.0" dyntype="filter" dynprm="0.02"/>
  </actuator>
</mujoco>
