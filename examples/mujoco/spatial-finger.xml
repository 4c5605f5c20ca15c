<!-- A two-joint finger whose tendons are MuJoCo spatial tendons, routed over
     sites and wrapping cylinders as a printed finger routes its cables
     through guides and over pins (docs/mujoco.md, "Spatial tendons"):

  tendon-sim step --mjcf examples/mujoco/spatial-finger.xml \
    --mjcf-joints mcp,pip --mjcf-motors drive_flex,drive_mid,drive_ext \
    --mjcf-tendons flexor,middle,extensor
  tendon-sim map --mjcf examples/mujoco/spatial-finger.xml ... --pose-deg 60,45

     Each tendon leaves its motor slider's site along the slider's axis to a
     guide fixed in the world (so that a metre of slider travel is a metre
     of tendon), then runs over the finger:
       flexor    palmar over the mcp and the pip, each between two guides
                 (its moment arms grow from 6.9 to 14.3 mm and from 1.3 to
                 4.8 mm as the joints flex);
       middle    around the dorsal cylinder of the mcp (6 mm, extending it),
                 palmar over the pip between two guides (3.6 to 10.2 mm);
       extensor  around the dorsal cylinders of both joints (6 mm).
     A cylinder's sidesite sits on the side the tendon wraps, and the guides
     either side of a cylinder where the tendon touches it over the whole
     range: MuJoCo then wraps on that side at every angle (guides level
     with the axis let it jump to the other side at some angles, which the
     binding's fit reports as a large error).
     Every guide sits on the link either side of the joint its segment
     crosses, so each moment arm depends on its own joint alone, and the
     binding fits it as a polynomial in that joint's angle. Gravity is off,
     so that the native plant, which has none, can be compared with it. -->
<mujoco model="spatial-finger">
  <option timestep="0.001" integrator="RK4" gravity="0 0 0"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.8 0.7 0.6 1"/>
    <site size="0.001"/>
  </default>
  <worldbody>
    <!-- The palm's guides and the mcp's dorsal cylinder (its axis along y). -->
    <site name="flex_palm" pos="-0.012 0 -0.008"/>
    <site name="mid_palm" pos="-0.007 0 0.005"/>
    <site name="ext_palm" pos="-0.007 0.001 0.005"/>
    <geom name="mcp_dorsal" type="cylinder" size="0.006 0.004" zaxis="0 1 0" rgba="0.5 0.5 0.6 1"/>
    <site name="mcp_dorsal_side" pos="0 0 0.012"/>
    <body name="proximal">
      <joint name="mcp" type="hinge" axis="0 1 0" range="-10 95" limited="true" damping="0.004"/>
      <geom type="capsule" fromto="0 0 0 0.045 0 0" size="0.006" mass="0.022"/>
      <site name="flex_p1" pos="0.012 0 -0.008"/>
      <site name="flex_p2" pos="0.040 0 -0.0015"/>
      <site name="mid_p1" pos="0.007 0 0.005"/>
      <site name="mid_p2" pos="0.035 0 -0.004"/>
      <site name="ext_p1" pos="0.007 0.001 0.005"/>
      <site name="ext_p2" pos="0.038 0.001 0.005"/>
      <geom name="pip_dorsal" type="cylinder" pos="0.045 0 0" size="0.006 0.004" zaxis="0 1 0" rgba="0.5 0.5 0.6 1"/>
      <site name="pip_dorsal_side" pos="0.045 0 0.012"/>
      <body name="distal" pos="0.045 0 0">
        <joint name="pip" type="hinge" axis="0 1 0" range="-5 100" limited="true" damping="0.001"/>
        <geom type="capsule" fromto="0 0 0 0.035 0 0" size="0.005" mass="0.012"/>
        <site name="flex_d" pos="0.005 0 -0.0015"/>
        <site name="mid_d" pos="0.010 0 -0.004"/>
        <site name="ext_d" pos="0.007 0.001 0.005"/>
      </body>
    </body>
    <!-- The motors: each slider moves along -x, away from its guide, to pull. -->
    <site name="flex_guide" pos="-0.1 0 -0.008"/>
    <site name="mid_guide" pos="-0.1 0 0.005"/>
    <site name="ext_guide" pos="-0.1 0.001 0.005"/>
    <body name="motor_flex" pos="-0.2 0 -0.008">
      <joint name="drive_flex" type="slide" axis="-1 0 0" damping="200"/>
      <geom type="box" size="0.01 0.01 0.01" mass="20"/>
      <site name="flex_motor"/>
    </body>
    <body name="motor_mid" pos="-0.2 0 0.005">
      <joint name="drive_mid" type="slide" axis="-1 0 0" damping="200"/>
      <geom type="box" size="0.01 0.01 0.01" mass="20"/>
      <site name="mid_motor"/>
    </body>
    <body name="motor_ext" pos="-0.2 0.001 0.005">
      <joint name="drive_ext" type="slide" axis="-1 0 0" damping="200"/>
      <geom type="box" size="0.01 0.01 0.01" mass="20"/>
      <site name="ext_motor"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="flexor" stiffness="50000" damping="30">
      <site site="flex_motor"/>
      <site site="flex_guide"/>
      <site site="flex_palm"/>
      <site site="flex_p1"/>
      <site site="flex_p2"/>
      <site site="flex_d"/>
    </spatial>
    <spatial name="middle" stiffness="50000" damping="30">
      <site site="mid_motor"/>
      <site site="mid_guide"/>
      <site site="mid_palm"/>
      <geom geom="mcp_dorsal" sidesite="mcp_dorsal_side"/>
      <site site="mid_p1"/>
      <site site="mid_p2"/>
      <site site="mid_d"/>
    </spatial>
    <spatial name="extensor" stiffness="50000" damping="30">
      <site site="ext_motor"/>
      <site site="ext_guide"/>
      <site site="ext_palm"/>
      <geom geom="mcp_dorsal" sidesite="mcp_dorsal_side"/>
      <site site="ext_p1"/>
      <site site="ext_p2"/>
      <geom geom="pip_dorsal" sidesite="pip_dorsal_side"/>
      <site site="ext_d"/>
    </spatial>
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
