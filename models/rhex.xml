<mujoco model="rhex">
  <compiler angle="radian" meshdir="assets" inertiafromgeom="false"/>

  <option timestep="0.00025" integrator="implicitfast" cone="elliptic" jacobian="sparse">
    <flag autoreset="disable"/>
  </option>

  <size nkey="1"/>

  <default>
    <default class="rhex">
      <geom priority="1" solref="0.001" solimp="0.95 0.99"/>
      <default class="hip">
        <joint armature="0.00182505" axis="0 1 0"/>
      </default>
      <default class="rim">
        <joint axis="0 1 0"/>
      </default>
      <default class="leg">
        <geom type="mesh" conaffinity="0" rgba="0.15 0.15 0.15 1"/>
      </default>
      <default class="shell">
        <geom type="box" conaffinity="0" rgba="0.75 0.55 0.2 1"/>
      </default>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" rgba="0.6 0.6 0.6 1"/>
      </default>
      <default class="marker">
        <site size="0.008 0 0" rgba="1 0.1 0.1 1"/>
      </default>
      <default class="motor">
        <general ctrlrange="-24 24" forcelimited="true" actlimited="false" forcerange="-0.291375 0.291375" gear="23" dyntype="dcmotor" dynprm="0" actearly="true" actdim="0" gaintype="dcmotor" biastype="dcmotor" gainprm="0.814667 0.0259"/>
      </default>
    </default>
  </default>

  <asset>
    <mesh name="flexible_rim0" file="flexible_rim0.obj"/>
    <mesh name="flexible_rim1" file="flexible_rim1.obj"/>
    <mesh name="flexible_rim2" file="flexible_rim2.obj"/>
    <mesh name="flexible_rim3" file="flexible_rim3.obj"/>
    <mesh name="flexible_rim4" file="flexible_rim4.obj"/>
    <mesh name="flexible_rim5" file="flexible_rim5.obj"/>
  </asset>

  <worldbody>
    <body name="chassis" childclass="rhex" pos="0 0 0.128829">
      <inertial pos="0.0443524 0 0.00538356" mass="5.792" diaginertia="0.0677008 0.114243 0.172698"/>
      <joint name="root" class="main" type="free"/>
      <geom name="chassis_shell" class="shell" size="0.235 0.185 0.029"/>
      <site name="imu" size="0.01"/>
      <site name="marker_front" class="marker" pos="0.205 0 0.033"/>
      <site name="marker_rear_left" class="marker" pos="-0.205 0.155 0.033"/>
      <site name="marker_rear_right" class="marker" pos="-0.205 -0.155 0.033"/>
      <site name="ir_rangefinder" size="0.01" pos="0.035 0 0.049" quat="0.688355 0 0.725374 0"/>
      <site name="ir_down" size="0.01" pos="0.295 0 0" quat="0.5 0 0.866025 0"/>
      <camera name="side_tracking" quat="0.785294 0.619123 0 0" pos="0 -1.4 0.35" mode="trackcom"/>
      <body name="leg_front_left" pos="0.152031 0.21 0">
        <inertial pos="-0.0156297 0 -0.00349855" quat="0 0.608761 0 0.793353" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
        <joint name="hip_front_left" class="hip"/>
        <geom name="leg_front_left_hub" class="visual" size="0.012 0.015" quat="0.707107 0.707107 0 0" type="cylinder"/>
        <geom name="leg_front_left_rim0" class="leg" mesh="flexible_rim0"/>
        <body name="leg_front_left_seg1" pos="-0.0325 0 -0.00553778">
          <inertial pos="-0.0102012 0 -0.0135905" quat="0.92388 0 0.382683 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
          <joint name="rim_front_left_1" class="rim" stiffness="23.0507" damping="0.0115253"/>
          <geom name="leg_front_left_rim1" class="leg" mesh="flexible_rim1"/>
          <body name="leg_front_left_seg2" pos="-0.0237917 0 -0.0237917">
            <inertial pos="-0.00203923 0 -0.0168703" quat="0.991445 0 0.130526 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
            <joint name="rim_front_left_2" class="rim" stiffness="48.6925" damping="0.0243463"/>
            <geom name="leg_front_left_rim2" class="leg" mesh="flexible_rim2"/>
            <body name="leg_front_left_seg3" pos="-0.00870835 0 -0.0325">
              <inertial pos="0.00666912 0 -0.0156297" quat="0.991445 0 -0.130526 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
              <joint name="rim_front_left_3" class="rim" stiffness="55.3219" damping="0.027661"/>
              <geom name="leg_front_left_rim3" class="leg" mesh="flexible_rim3"/>
              <body name="leg_front_left_seg4" pos="0.00870835 0 -0.0325">
                <inertial pos="0.0135905 0 -0.0102012" quat="0 0.92388 0 0.382683" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
                <joint name="rim_front_left_4" class="rim" stiffness="69.0019" damping="0.034501"/>
                <geom name="leg_front_left_rim4" class="leg" mesh="flexible_rim4"/>
                <body name="leg_front_left_seg5" pos="0.0237917 0 -0.0237917">
                  <inertial pos="0.0168703 0 -0.00203923" quat="0 0.793353 0 0.608761" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
                  <joint name="rim_front_left_5" class="rim" stiffness="5.36636" damping="0.00268318"/>
                  <geom name="leg_front_left_rim5" class="leg" mesh="flexible_rim5"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="leg_middle_left" pos="0 0.21 0">
        <inertial pos="-0.0156297 0 -0.00349855" quat="0 0.608761 0 0.793353" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
        <joint name="hip_middle_left" class="hip"/>
        <geom name="leg_middle_left_hub" class="visual" size="0.012 0.015" quat="0.707107 0.707107 0 0" type="cylinder"/>
        <geom name="leg_middle_left_rim0" class="leg" mesh="flexible_rim0"/>
        <body name="leg_middle_left_seg1" pos="-0.0325 0 -0.00553778">
          <inertial pos="-0.0102012 0 -0.0135905" quat="0.92388 0 0.382683 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
          <joint name="rim_middle_left_1" class="rim" stiffness="23.0507" damping="0.0115253"/>
          <geom name="leg_middle_left_rim1" class="leg" mesh="flexible_rim1"/>
          <body name="leg_middle_left_seg2" pos="-0.0237917 0 -0.0237917">
            <inertial pos="-0.00203923 0 -0.0168703" quat="0.991445 0 0.130526 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
            <joint name="rim_middle_left_2" class="rim" stiffness="48.6925" damping="0.0243463"/>
            <geom name="leg_middle_left_rim2" class="leg" mesh="flexible_rim2"/>
            <body name="leg_middle_left_seg3" pos="-0.00870835 0 -0.0325">
              <inertial pos="0.00666912 0 -0.0156297" quat="0.991445 0 -0.130526 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
              <joint name="rim_middle_left_3" class="rim" stiffness="55.3219" damping="0.027661"/>
              <geom name="leg_middle_left_rim3" class="leg" mesh="flexible_rim3"/>
              <body name="leg_middle_left_seg4" pos="0.00870835 0 -0.0325">
                <inertial pos="0.0135905 0 -0.0102012" quat="0 0.92388 0 0.382683" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
                <joint name="rim_middle_left_4" class="rim" stiffness="69.0019" damping="0.034501"/>
                <geom name="leg_middle_left_rim4" class="leg" mesh="flexible_rim4"/>
                <body name="leg_middle_left_seg5" pos="0.0237917 0 -0.0237917">
                  <inertial pos="0.0168703 0 -0.00203923" quat="0 0.793353 0 0.608761" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
                  <joint name="rim_middle_left_5" class="rim" stiffness="5.36636" damping="0.00268318"/>
                  <geom name="leg_middle_left_rim5" class="leg" mesh="flexible_rim5"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="leg_hind_left" pos="-0.152031 0.21 0">
        <inertial pos="-0.0156297 0 -0.00349855" quat="0 0.608761 0 0.793353" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
        <joint name="hip_hind_left" class="hip"/>
        <geom name="leg_hind_left_hub" class="visual" size="0.012 0.015" quat="0.707107 0.707107 0 0" type="cylinder"/>
        <geom name="leg_hind_left_rim0" class="leg" mesh="flexible_rim0"/>
        <body name="leg_hind_left_seg1" pos="-0.0325 0 -0.00553778">
          <inertial pos="-0.0102012 0 -0.0135905" quat="0.92388 0 0.382683 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
          <joint name="rim_hind_left_1" class="rim" stiffness="23.0507" damping="0.0115253"/>
          <geom name="leg_hind_left_rim1" class="leg" mesh="flexible_rim1"/>
          <body name="leg_hind_left_seg2" pos="-0.0237917 0 -0.0237917">
            <inertial pos="-0.00203923 0 -0.0168703" quat="0.991445 0 0.130526 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
            <joint name="rim_hind_left_2" class="rim" stiffness="48.6925" damping="0.0243463"/>
            <geom name="leg_hind_left_rim2" class="leg" mesh="flexible_rim2"/>
            <body name="leg_hind_left_seg3" pos="-0.00870835 0 -0.0325">
              <inertial pos="0.00666912 0 -0.0156297" quat="0.991445 0 -0.130526 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
              <joint name="rim_hind_left_3" class="rim" stiffness="55.3219" damping="0.027661"/>
              <geom name="leg_hind_left_rim3" class="leg" mesh="flexible_rim3"/>
              <body name="leg_hind_left_seg4" pos="0.00870835 0 -0.0325">
                <inertial pos="0.0135905 0 -0.0102012" quat="0 0.92388 0 0.382683" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
                <joint name="rim_hind_left_4" class="rim" stiffness="69.0019" damping="0.034501"/>
                <geom name="leg_hind_left_rim4" class="leg" mesh="flexible_rim4"/>
                <body name="leg_hind_left_seg5" pos="0.0237917 0 -0.0237917">
                  <inertial pos="0.0168703 0 -0.00203923" quat="0 0.793353 0 0.608761" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
                  <joint name="rim_hind_left_5" class="rim" stiffness="5.36636" damping="0.00268318"/>
                  <geom name="leg_hind_left_rim5" class="leg" mesh="flexible_rim5"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="leg_front_right" pos="0.152031 -0.21 0">
        <inertial pos="-0.0156297 0 -0.00349855" quat="0 0.608761 0 0.793353" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
        <joint name="hip_front_right" class="hip"/>
        <geom name="leg_front_right_hub" class="visual" size="0.012 0.015" quat="0.707107 0.707107 0 0" type="cylinder"/>
        <geom name="leg_front_right_rim0" class="leg" mesh="flexible_rim0"/>
        <body name="leg_front_right_seg1" pos="-0.0325 0 -0.00553778">
          <inertial pos="-0.0102012 0 -0.0135905" quat="0.92388 0 0.382683 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
          <joint name="rim_front_right_1" class="rim" stiffness="23.0507" damping="0.0115253"/>
          <geom name="leg_front_right_rim1" class="leg" mesh="flexible_rim1"/>
          <body name="leg_front_right_seg2" pos="-0.0237917 0 -0.0237917">
            <inertial pos="-0.00203923 0 -0.0168703" quat="0.991445 0 0.130526 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
            <joint name="rim_front_right_2" class="rim" stiffness="48.6925" damping="0.0243463"/>
            <geom name="leg_front_right_rim2" class="leg" mesh="flexible_rim2"/>
            <body name="leg_front_right_seg3" pos="-0.00870835 0 -0.0325">
              <inertial pos="0.00666912 0 -0.0156297" quat="0.991445 0 -0.130526 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
              <joint name="rim_front_right_3" class="rim" stiffness="55.3219" damping="0.027661"/>
              <geom name="leg_front_right_rim3" class="leg" mesh="flexible_rim3"/>
              <body name="leg_front_right_seg4" pos="0.00870835 0 -0.0325">
                <inertial pos="0.0135905 0 -0.0102012" quat="0 0.92388 0 0.382683" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
                <joint name="rim_front_right_4" class="rim" stiffness="69.0019" damping="0.034501"/>
                <geom name="leg_front_right_rim4" class="leg" mesh="flexible_rim4"/>
                <body name="leg_front_right_seg5" pos="0.0237917 0 -0.0237917">
                  <inertial pos="0.0168703 0 -0.00203923" quat="0 0.793353 0 0.608761" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
                  <joint name="rim_front_right_5" class="rim" stiffness="5.36636" damping="0.00268318"/>
                  <geom name="leg_front_right_rim5" class="leg" mesh="flexible_rim5"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="leg_middle_right" pos="0 -0.21 0">
        <inertial pos="-0.0156297 0 -0.00349855" quat="0 0.608761 0 0.793353" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
        <joint name="hip_middle_right" class="hip"/>
        <geom name="leg_middle_right_hub" class="visual" size="0.012 0.015" quat="0.707107 0.707107 0 0" type="cylinder"/>
        <geom name="leg_middle_right_rim0" class="leg" mesh="flexible_rim0"/>
        <body name="leg_middle_right_seg1" pos="-0.0325 0 -0.00553778">
          <inertial pos="-0.0102012 0 -0.0135905" quat="0.92388 0 0.382683 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
          <joint name="rim_middle_right_1" class="rim" stiffness="23.0507" damping="0.0115253"/>
          <geom name="leg_middle_right_rim1" class="leg" mesh="flexible_rim1"/>
          <body name="leg_middle_right_seg2" pos="-0.0237917 0 -0.0237917">
            <inertial pos="-0.00203923 0 -0.0168703" quat="0.991445 0 0.130526 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
            <joint name="rim_middle_right_2" class="rim" stiffness="48.6925" damping="0.0243463"/>
            <geom name="leg_middle_right_rim2" class="leg" mesh="flexible_rim2"/>
            <body name="leg_middle_right_seg3" pos="-0.00870835 0 -0.0325">
              <inertial pos="0.00666912 0 -0.0156297" quat="0.991445 0 -0.130526 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
              <joint name="rim_middle_right_3" class="rim" stiffness="55.3219" damping="0.027661"/>
              <geom name="leg_middle_right_rim3" class="leg" mesh="flexible_rim3"/>
              <body name="leg_middle_right_seg4" pos="0.00870835 0 -0.0325">
                <inertial pos="0.0135905 0 -0.0102012" quat="0 0.92388 0 0.382683" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
                <joint name="rim_middle_right_4" class="rim" stiffness="69.0019" damping="0.034501"/>
                <geom name="leg_middle_right_rim4" class="leg" mesh="flexible_rim4"/>
                <body name="leg_middle_right_seg5" pos="0.0237917 0 -0.0237917">
                  <inertial pos="0.0168703 0 -0.00203923" quat="0 0.793353 0 0.608761" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
                  <joint name="rim_middle_right_5" class="rim" stiffness="5.36636" damping="0.00268318"/>
                  <geom name="leg_middle_right_rim5" class="leg" mesh="flexible_rim5"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="leg_hind_right" pos="-0.152031 -0.21 0">
        <inertial pos="-0.0156297 0 -0.00349855" quat="0 0.608761 0 0.793353" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
        <joint name="hip_hind_right" class="hip"/>
        <geom name="leg_hind_right_hub" class="visual" size="0.012 0.015" quat="0.707107 0.707107 0 0" type="cylinder"/>
        <geom name="leg_hind_right_rim0" class="leg" mesh="flexible_rim0"/>
        <body name="leg_hind_right_seg1" pos="-0.0325 0 -0.00553778">
          <inertial pos="-0.0102012 0 -0.0135905" quat="0.92388 0 0.382683 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
          <joint name="rim_hind_right_1" class="rim" stiffness="23.0507" damping="0.0115253"/>
          <geom name="leg_hind_right_rim1" class="leg" mesh="flexible_rim1"/>
          <body name="leg_hind_right_seg2" pos="-0.0237917 0 -0.0237917">
            <inertial pos="-0.00203923 0 -0.0168703" quat="0.991445 0 0.130526 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
            <joint name="rim_hind_right_2" class="rim" stiffness="48.6925" damping="0.0243463"/>
            <geom name="leg_hind_right_rim2" class="leg" mesh="flexible_rim2"/>
            <body name="leg_hind_right_seg3" pos="-0.00870835 0 -0.0325">
              <inertial pos="0.00666912 0 -0.0156297" quat="0.991445 0 -0.130526 0" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
              <joint name="rim_hind_right_3" class="rim" stiffness="55.3219" damping="0.027661"/>
              <geom name="leg_hind_right_rim3" class="leg" mesh="flexible_rim3"/>
              <body name="leg_hind_right_seg4" pos="0.00870835 0 -0.0325">
                <inertial pos="0.0135905 0 -0.0102012" quat="0 0.92388 0 0.382683" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
                <joint name="rim_hind_right_4" class="rim" stiffness="69.0019" damping="0.034501"/>
                <geom name="leg_hind_right_rim4" class="leg" mesh="flexible_rim4"/>
                <body name="leg_hind_right_seg5" pos="0.0237917 0 -0.0237917">
                  <inertial pos="0.0168703 0 -0.00203923" quat="0 0.793353 0 0.608761" mass="0.0113333" diaginertia="1.80423e-06 1.01524e-06 9.11012e-07"/>
                  <joint name="rim_hind_right_5" class="rim" stiffness="5.36636" damping="0.00268318"/>
                  <geom name="leg_hind_right_rim5" class="leg" mesh="flexible_rim5"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="motor_front_left" class="motor" joint="hip_front_left"/>
    <general name="motor_middle_left" class="motor" joint="hip_middle_left"/>
    <general name="motor_hind_left" class="motor" joint="hip_hind_left"/>
    <general name="motor_front_right" class="motor" joint="hip_front_right"/>
    <general name="motor_middle_right" class="motor" joint="hip_middle_right"/>
    <general name="motor_hind_right" class="motor" joint="hip_hind_right"/>
  </actuator>

  <sensor>
    <jointpos joint="hip_front_left" name="hip_angle_front_left"/>
    <jointpos joint="hip_middle_left" name="hip_angle_middle_left"/>
    <jointpos joint="hip_hind_left" name="hip_angle_hind_left"/>
    <jointpos joint="hip_front_right" name="hip_angle_front_right"/>
    <jointpos joint="hip_middle_right" name="hip_angle_middle_right"/>
    <jointpos joint="hip_hind_right" name="hip_angle_hind_right"/>
    <jointvel joint="hip_front_left" name="hip_speed_front_left"/>
    <jointvel joint="hip_middle_left" name="hip_speed_middle_left"/>
    <jointvel joint="hip_hind_left" name="hip_speed_hind_left"/>
    <jointvel joint="hip_front_right" name="hip_speed_front_right"/>
    <jointvel joint="hip_middle_right" name="hip_speed_middle_right"/>
    <jointvel joint="hip_hind_right" name="hip_speed_hind_right"/>

    <actuatorfrc actuator="motor_front_left" name="motor_torque_front_left"/>

    <actuatorfrc actuator="motor_middle_left" name="motor_torque_middle_left"/>

    <actuatorfrc actuator="motor_hind_left" name="motor_torque_hind_left"/>

    <actuatorfrc actuator="motor_front_right" name="motor_torque_front_right"/>

    <actuatorfrc actuator="motor_middle_right" name="motor_torque_middle_right"/>

    <actuatorfrc actuator="motor_hind_right" name="motor_torque_hind_right"/>
    <framequat objtype="site" objname="imu" name="imu_quat"/>
    <gyro site="imu" name="imu_gyro"/>
    <accelerometer site="imu" name="imu_accel"/>
    <framepos objtype="site" objname="marker_front" name="marker_front_pos"/>
    <framepos objtype="site" objname="marker_rear_left" name="marker_rear_left_pos"/>
    <framepos objtype="site" objname="marker_rear_right" name="marker_rear_right_pos"/>
    <rangefinder site="ir_rangefinder" name="ir_range"/>
    <subtreecom body="chassis" name="com_pos"/>
    <subtreelinvel body="chassis" name="com_vel"/>
    <rangefinder site="ir_down" name="ir_down_range"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 0 0.126829 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0" ctrl="0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
