<mujoco model="rhex hurdle scene">
  <include file="rhex.xml"/>

  <statistic center="0 0 0.1" extent="0.8"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-20" offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0"
      width="512" height="3072"/>
    <texture name="groundplane" type="2d" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
      rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5"
      reflectance="0.2"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <!-- plain ground: the robot's geoms carry the contact model (priority 1, rhex.xml) -->
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane"/>
    <camera name="overview" pos="1.2 -1.6 0.9" xyaxes="0.8 0.6 0 -0.25 0.33 0.91"/>
    <geom name="hurdle" type="box" pos="3.01 0 0.0475" size="0.01 0.5 0.0475" rgba="0.8 0.2 0.1 1"/>
  </worldbody>
  <sensor>
    <contact name="touch_hurdle" geom1="hurdle" subtree2="chassis" data="found"/>
    <contact name="ground_floor" geom1="floor" subtree2="chassis" data="found pos" reduce="mindist" num="1"/>
    <contact name="shell_floor" geom1="floor" geom2="chassis_shell" data="found"/>
  </sensor>
</mujoco>
