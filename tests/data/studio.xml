<mujoco model="user-studio">
  <worldbody>
    <light pos="2 1.5 2.4" dir="0 0 -1" castshadow="false"/>
    <geom name="floor" type="plane" size="5 5 0.1" rgba="0.6 0.5 0.4 1"/>
    <geom name="wall_s" type="box" pos="2 -0.05 1.25" size="2.1 0.05 1.25" rgba="0.9 0.9 0.85 1"/>
    <geom name="wall_n" type="box" pos="2 3.05 1.25" size="2.1 0.05 1.25" rgba="0.9 0.9 0.85 1"/>
    <geom name="wall_w" type="box" pos="-0.05 1.5 1.25" size="0.05 1.6 1.25" rgba="0.9 0.9 0.85 1"/>
    <geom name="wall_e" type="box" pos="4.05 1.5 1.25" size="0.05 1.6 1.25" rgba="0.9 0.9 0.85 1"/>
    <body name="chair1" pos="3.2 2.3 0">
      <geom type="box" pos="0 0 0.45" size="0.23 0.23 0.03" rgba="0.8 0.1 0.1 1"/>
      <geom type="box" pos="0 0.2 0.7" size="0.23 0.03 0.25" rgba="0.8 0.1 0.1 1"/>
    </body>
    <body name="bed1" pos="0.9 1.2 0">
      <geom type="box" pos="0 0 0.25" size="0.8 1.0 0.25" rgba="0.1 0.2 0.8 1"/>
    </body>
  </worldbody>
</mujoco>
