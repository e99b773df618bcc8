<mujoco model="hex_tilted">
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
      <inertial pos="0 0 0" mass="0.72" fullinertia="0.002449 0.0026178 0.0049468 0 0 0"/>
      <geom name="hub" type="box" size="0.035 0.028000000000000004 0.012" pos="0 0 0" rgba="0.18 0.18 0.2 1.0"/>
      <geom name="nose" type="box" size="0.007000000000000001 0.007000000000000001 0.006" pos="0.035 0 0.014" rgba="0.95 0.75 0.1 1.0"/>
      <geom name="arm1" type="capsule" size="0.005" fromto="0 0 0 0 -0.14 0" rgba="0.18 0.18 0.2 1.0"/>
      <geom name="motor1" type="cylinder" size="0.011 0.008" pos="0.00273616114660535 -0.14 -0.007517540966287268" zaxis="-0.3420201433256687 0 0.9396926207859084" rgba="0.55 0.55 0.58 1.0"/>
      <geom name="disc1" type="cylinder" size="0.06649999999999999 0.0015" pos="-0.0006840402866513374 -0.14 0.001879385241571817" zaxis="-0.3420201433256687 0 0.9396926207859084" rgba="0.86 0.3 0.24 0.55"/>
      <geom name="arm2" type="capsule" size="0.005" fromto="0 0 0 0 0.14 0" rgba="0.18 0.18 0.2 1.0"/>
      <geom name="motor2" type="cylinder" size="0.011 0.008" pos="0.00273616114660535 0.14 -0.007517540966287268" zaxis="-0.3420201433256687 0 0.9396926207859084" rgba="0.55 0.55 0.58 1.0"/>
      <geom name="disc2" type="cylinder" size="0.06649999999999999 0.0015" pos="-0.0006840402866513374 0.14 0.001879385241571817" zaxis="-0.3420201433256687 0 0.9396926207859084" rgba="0.22 0.47 0.86 0.55"/>
      <geom name="arm3" type="capsule" size="0.005" fromto="0 0 0 0.12124355652982143 0.06999999999999999 0" rgba="0.18 0.18 0.2 1.0"/>
      <geom name="motor3" type="cylinder" size="0.011 0.008" pos="0.11987547595651875 0.07236958506180818 -0.007517540966287268" zaxis="0.17101007166283433 -0.29619813272602386 0.9396926207859084" rgba="0.55 0.55 0.58 1.0"/>
      <geom name="disc3" type="cylinder" size="0.06649999999999999 0.0015" pos="0.1215855766731471 0.06940760373454795 0.001879385241571817" zaxis="0.17101007166283433 -0.29619813272602386 0.9396926207859084" rgba="0.86 0.3 0.24 0.55"/>
      <geom name="arm4" type="capsule" size="0.005" fromto="0 0 0 -0.12124355652982143 -0.06999999999999999 0" rgba="0.18 0.18 0.2 1.0"/>
      <geom name="motor4" type="cylinder" size="0.011 0.008" pos="-0.1226116371031241 -0.0676304149381918 -0.007517540966287268" zaxis="0.17101007166283433 -0.29619813272602386 0.9396926207859084" rgba="0.55 0.55 0.58 1.0"/>
      <geom name="disc4" type="cylinder" size="0.06649999999999999 0.0015" pos="-0.12090153638649576 -0.07059239626545204 0.001879385241571817" zaxis="0.17101007166283433 -0.29619813272602386 0.9396926207859084" rgba="0.22 0.47 0.86 0.55"/>
      <geom name="arm5" type="capsule" size="0.005" fromto="0 0 0 0.12124355652982143 -0.06999999999999999 0" rgba="0.18 0.18 0.2 1.0"/>
      <geom name="motor5" type="cylinder" size="0.011 0.008" pos="0.11987547595651875 -0.07236958506180818 -0.007517540966287268" zaxis="0.17101007166283433 0.29619813272602386 0.9396926207859084" rgba="0.55 0.55 0.58 1.0"/>
      <geom name="disc5" type="cylinder" size="0.06649999999999999 0.0015" pos="0.1215855766731471 -0.06940760373454795 0.001879385241571817" zaxis="0.17101007166283433 0.29619813272602386 0.9396926207859084" rgba="0.22 0.47 0.86 0.55"/>
      <geom name="arm6" type="capsule" size="0.005" fromto="0 0 0 -0.12124355652982143 0.06999999999999999 0" rgba="0.18 0.18 0.2 1.0"/>
      <geom name="motor6" type="cylinder" size="0.011 0.008" pos="-0.1226116371031241 0.0676304149381918 -0.007517540966287268" zaxis="0.17101007166283433 0.29619813272602386 0.9396926207859084" rgba="0.55 0.55 0.58 1.0"/>
      <geom name="disc6" type="cylinder" size="0.06649999999999999 0.0015" pos="-0.12090153638649576 0.07059239626545204 0.001879385241571817" zaxis="0.17101007166283433 0.29619813272602386 0.9396926207859084" rgba="0.86 0.3 0.24 0.55"/>
      <site name="rotor1" pos="0 -0.14 0" zaxis="-0.3420201433256687 0 0.9396926207859084" size="0.005" group="2"/>
      <site name="rotor2" pos="0 0.14 0" zaxis="-0.3420201433256687 0 0.9396926207859084" size="0.005" group="2"/>
      <site name="rotor3" pos="0.12124355652982143 0.06999999999999999 0" zaxis="0.17101007166283433 -0.29619813272602386 0.9396926207859084" size="0.005" group="2"/>
      <site name="rotor4" pos="-0.12124355652982143 -0.06999999999999999 0" zaxis="0.17101007166283433 -0.29619813272602386 0.9396926207859084" size="0.005" group="2"/>
      <site name="rotor5" pos="0.12124355652982143 -0.06999999999999999 0" zaxis="0.17101007166283433 0.29619813272602386 0.9396926207859084" size="0.005" group="2"/>
      <site name="rotor6" pos="-0.12124355652982143 0.06999999999999999 0" zaxis="0.17101007166283433 0.29619813272602386 0.9396926207859084" size="0.005" group="2"/>
    </body>
  </worldbody>
  <custom><numeric name="mjrotor" size="108"/></custom>
  <size nuserdata="10"/>
  <actuator>
    <general name="rotor1" site="rotor1" gear="0 0 9.339520823768497e-07 0 0 7.684860627233614e-09" ctrlrange="-1.0 4840000.0" dyntype="user" gaintype="user" dynprm="0.02 0.02 0 0 2200.0 20261215.0 0.0015369721254467226"/>
    <general name="rotor2" site="rotor2" gear="0 0 9.339520823768497e-07 0 0 -7.684860627233614e-09" ctrlrange="-1.0 4840000.0" dyntype="user" gaintype="user" dynprm="0.02 0.02 0 0 2200.0 20261215.0 0.0015369721254467226"/>
    <general name="rotor3" site="rotor3" gear="0 0 9.339520823768497e-07 0 0 7.684860627233614e-09" ctrlrange="-1.0 4840000.0" dyntype="user" gaintype="user" dynprm="0.02 0.02 0 0 2200.0 20261215.0 0.0015369721254467226"/>
    <general name="rotor4" site="rotor4" gear="0 0 9.339520823768497e-07 0 0 -7.684860627233614e-09" ctrlrange="-1.0 4840000.0" dyntype="user" gaintype="user" dynprm="0.02 0.02 0 0 2200.0 20261215.0 0.0015369721254467226"/>
    <general name="rotor5" site="rotor5" gear="0 0 9.339520823768497e-07 0 0 -7.684860627233614e-09" ctrlrange="-1.0 4840000.0" dyntype="user" gaintype="user" dynprm="0.02 0.02 0 0 2200.0 20261215.0 0.0015369721254467226"/>
    <general name="rotor6" site="rotor6" gear="0 0 9.339520823768497e-07 0 0 7.684860627233614e-09" ctrlrange="-1.0 4840000.0" dyntype="user" gaintype="user" dynprm="0.02 0.02 0 0 2200.0 20261215.0 0.0015369721254467226"/>
  </actuator>
</mujoco>
