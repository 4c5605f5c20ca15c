<!-- A two-joint tendon-driven finger written by hand as a MuJoCo user would,
     to run under tendon's controllers (tendon-sim step --mjcf, docs/mujoco.md):

  tendon-sim step --mjcf examples/mujoco/two-joint-finger.xml \
    --mjcf-joints mcp,pip --mjcf-motors drive_flex,drive_mid,drive_ext \
    --mjcf-tendons flexor,middle,extensor

     Two capsule links under gravity with MuJoCo's own joint limits; three
     actuators, each a slider of the motor's reflected mass with a general
     actuator whose control is the voltage (gain [N/V], back-EMF as a velocity
     bias [N*s/m], the current limit as the force range); three fixed tendons
     of length x_i - (R^T q)_i whose stiffness and damping tendon takes as a
     pull-only spring. The map they give is fingers/examples/two-joint.json's:
       R = [[0.007, -0.006, -0.006], [0.005, 0.004, -0.006]] m. -->
<mujoco model="two-joint-finger">
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81"/>
  <default>
    <geom type="capsule" size="0.006" rgba="0.8 0.7 0.6 1" contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <body name="proximal" pos="0 0 0.1">
      <joint name="mcp" type="hinge" axis="0 1 0" range="-10 95" limited="true" damping="0.004"/>
      <geom fromto="0 0 0 0.045 0 0" mass="0.022"/>
      <body name="distal" pos="0.045 0 0">
        <joint name="pip" type="hinge" axis="0 1 0" range="-5 100" limited="true" damping="0.001"/>
        <geom fromto="0 0 0 0.035 0 0" size="0.005" mass="0.012"/>
      </body>
    </body>
    <body name="motor_flex" pos="-0.2 0 0">
      <joint name="drive_flex" type="slide" axis="1 0 0" damping="200"/>
      <geom type="box" size="0.01 0.01 0.01" mass="20"/>
    </body>
    <body name="motor_mid" pos="-0.2 0.05 0">
      <joint name="drive_mid" type="slide" axis="1 0 0" damping="200"/>
      <geom type="box" size="0.01 0.01 0.01" mass="20"/>
    </body>
    <body name="motor_ext" pos="-0.2 0.1 0">
      <joint name="drive_ext" type="slide" axis="1 0 0" damping="200"/>
      <geom type="box" size="0.01 0.01 0.01" mass="20"/>
    </body>
  </worldbody>
  <tendon>
    <fixed name="flexor" stiffness="50000" damping="30">
      <joint joint="drive_flex" coef="1"/>
      <joint joint="mcp" coef="-0.007"/>
      <joint joint="pip" coef="-0.005"/>
    </fixed>
    <fixed name="middle" stiffness="50000" damping="30">
      <joint joint="drive_mid" coef="1"/>
      <joint joint="mcp" coef="0.006"/>
      <joint joint="pip" coef="-0.004"/>
    </fixed>
    <fixed name="extensor" stiffness="50000" damping="30">
      <joint joint="drive_ext" coef="1"/>
      <joint joint="mcp" coef="0.006"/>
      <joint joint="pip" coef="0.006"/>
    </fixed>
  </tendon>
  <actuator>
    <general name="motor_flex" joint="drive_flex" gainprm="20" biastype="affine" biasprm="0 0 -5000"
             ctrllimited="true" ctrlrange="-12 12" forcelimited="true" forcerange="-150 150"/>
    <general name="motor_mid" joint="drive_mid" gainprm="20" biastype="affine" biasprm="0 0 -5000"
             ctrllimited="true" ctrlrange="-12 12" forcelimited="true" forcerange="-150 150"/>
    <general name="motor_ext" joint="drive_ext" gainprm="20" biastype="affine" biasprm="0 0 -5000"
             ctrllimited="true" ctrlrange="-12 12" forcelimited="true" forcerange="-150 150"/>
  </actuator>
</mujoco>
