<?xml version="1.0"?>
<!--
  One 7-DoF platform of the Robotic Space Simulator: an auxiliary joint (linear track or yaw
  turntable) carrying the hexapod base {C}, six U-P-S legs and the top plate {P}.

  URDF describes trees only. Each leg is a branch: universal joint (two revolutes, u1 about x then
  u2 about y of a frame whose z axis is the leg's neutral direction), prismatic actuator along the
  leg, spherical joint (three revolutes s1, s2, s3 about x, y, z) ending in the leg tip. The top
  plate hangs from {C} on its own floating joint. The six loops (leg tip == plate socket, a rigid
  6D closure) are listed in the <rss_pin_platform> element below, with the limits URDF cannot
  express (joint cones, the plate's yaw); rss_pin/platform/model.py adds the loops to the Pinocchio model
  as RigidConstraintModel(CONTACT_6D). URDF parsers ignore that element.

  All numbers come from the YAML geometry file (see slide.yaml); angles there are in degrees.
-->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">

  <xacro:macro name="rss_box_inertial" params="mass sx sy sz">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="${mass}"/>
      <inertia ixx="${mass*(sy*sy+sz*sz)/12.0}" ixy="0" ixz="0"
               iyy="${mass*(sx*sx+sz*sz)/12.0}" iyz="0" izz="${mass*(sx*sx+sy*sy)/12.0}"/>
    </inertial>
  </xacro:macro>

  <!-- solid cylinder along z, centred at z = cz -->
  <xacro:macro name="rss_cylinder_inertial" params="mass radius length cz">
    <inertial>
      <origin xyz="0 0 ${cz}" rpy="0 0 0"/>
      <mass value="${mass}"/>
      <inertia ixx="${mass*(3*radius*radius+length*length)/12.0}" ixy="0" ixz="0"
               iyy="${mass*(3*radius*radius+length*length)/12.0}" iyz="0"
               izz="${mass*radius*radius/2.0}"/>
    </inertial>
  </xacro:macro>

  <xacro:macro name="rss_small_inertial">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/>
    </inertial>
  </xacro:macro>

  <!-- Visual geometry (rss-pin view draws it; kinematics and dynamics ignore it): simple solids
       in the colours of rss_pin/viz, the legs' cylinders and rods at their own radii -->
  <xacro:macro name="rss_visual_box" params="xyz rpy size rgba">
    <visual>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <geometry><box size="${size}"/></geometry>
      <material name="rgba ${rgba}"><color rgba="${rgba}"/></material>
    </visual>
  </xacro:macro>
  <xacro:macro name="rss_visual_cylinder" params="xyz rpy radius length rgba">
    <visual>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <geometry><cylinder radius="${radius}" length="${length}"/></geometry>
      <material name="rgba ${rgba}"><color rgba="${rgba}"/></material>
    </visual>
  </xacro:macro>

  <xacro:macro name="rss_revolute" params="name parent child axis cone effort velocity">
    <joint name="${name}" type="revolute">
      <parent link="${parent}"/>
      <child link="${child}"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <axis xyz="${axis}"/>
      <limit lower="${-cone}" upper="${cone}" effort="${effort}" velocity="${velocity}"/>
    </joint>
  </xacro:macro>

  <!-- Leg i: base anchor at angle theta_a on the base circle, top anchor at theta_b on the top circle -->
  <xacro:macro name="rss_leg" params="g i theta_a theta_b">
    <xacro:property name="h" value="${g.hexapod}"/>
    <xacro:property name="ax" value="${h.base_radius*cos(theta_a)}"/>
    <xacro:property name="ay" value="${h.base_radius*sin(theta_a)}"/>
    <xacro:property name="bx" value="${h.top_radius*cos(theta_b)}"/>
    <xacro:property name="by" value="${h.top_radius*sin(theta_b)}"/>
    <!-- neutral leg direction n0 = (b + [0 0 h0] - a)/|.|, as rpy = (0, acos(n_z), atan2(n_y, n_x)) -->
    <xacro:property name="dx" value="${bx-ax}"/>
    <xacro:property name="dy" value="${by-ay}"/>
    <xacro:property name="l0" value="${sqrt(dx*dx+dy*dy+h.neutral_height**2)}"/>
    <xacro:property name="leg_rpy" value="0 ${acos(h.neutral_height/l0)} ${atan2(dy, dx)}"/>
    <xacro:property name="stroke" value="${h.leg_length_max-h.leg_length_min}"/>
    <xacro:property name="ucone" value="${radians(h.universal_cone_deg)}"/>
    <xacro:property name="scone" value="${radians(h.spherical_cone_deg)}"/>
    <xacro:property name="cyl_len" value="${h.leg_length_min-0.15}"/>
    <xacro:property name="rod_len" value="${stroke+0.20}"/>

    <link name="leg${i}_cross"><xacro:rss_small_inertial/></link>
    <link name="leg${i}_cylinder">
      <xacro:rss_cylinder_inertial mass="${h.cylinder.mass}" radius="${h.cylinder.radius}"
                                   length="${cyl_len}" cz="${cyl_len/2}"/>
      <xacro:rss_visual_cylinder xyz="0 0 ${cyl_len/2}" rpy="0 0 0" radius="${h.cylinder.radius}"
                                 length="${cyl_len}" rgba="0.55 0.57 0.60 1"/>
    </link>
    <link name="leg${i}_rod">
      <xacro:rss_cylinder_inertial mass="${h.rod.mass}" radius="${h.rod.radius}"
                                   length="${rod_len}" cz="${-rod_len/2}"/>
      <xacro:rss_visual_cylinder xyz="0 0 ${-rod_len/2}" rpy="0 0 0" radius="${h.rod.radius}"
                                 length="${rod_len}" rgba="0.85 0.86 0.88 1"/>
    </link>
    <link name="leg${i}_ball1"><xacro:rss_small_inertial/></link>
    <link name="leg${i}_ball2"><xacro:rss_small_inertial/></link>
    <link name="leg${i}_tip"><xacro:rss_small_inertial/></link>
    <link name="leg${i}_socket"/>

    <joint name="leg${i}_u1" type="revolute">
      <parent link="carriage"/>
      <child link="leg${i}_cross"/>
      <origin xyz="${ax} ${ay} 0" rpy="${leg_rpy}"/>
      <axis xyz="1 0 0"/>
      <limit lower="${-ucone}" upper="${ucone}" effort="0" velocity="10"/>
    </joint>
    <xacro:rss_revolute name="leg${i}_u2" parent="leg${i}_cross" child="leg${i}_cylinder"
                        axis="0 1 0" cone="${ucone}" effort="0" velocity="10"/>
    <joint name="leg${i}_p" type="prismatic">
      <parent link="leg${i}_cylinder"/>
      <child link="leg${i}_rod"/>
      <!-- q = 0 is the fully retracted leg: length = leg_length_min + q -->
      <origin xyz="0 0 ${h.leg_length_min}" rpy="0 0 0"/>
      <axis xyz="0 0 1"/>
      <limit lower="0" upper="${stroke}" effort="${h.leg_effort}" velocity="${h.leg_velocity}"/>
    </joint>
    <xacro:rss_revolute name="leg${i}_s1" parent="leg${i}_rod" child="leg${i}_ball1"
                        axis="1 0 0" cone="${scone}" effort="0" velocity="10"/>
    <xacro:rss_revolute name="leg${i}_s2" parent="leg${i}_ball1" child="leg${i}_ball2"
                        axis="0 1 0" cone="${scone}" effort="0" velocity="10"/>
    <!-- a ball joint does not limit twist about the leg: s3 gets the full turn -->
    <xacro:rss_revolute name="leg${i}_s3" parent="leg${i}_ball2" child="leg${i}_tip"
                        axis="0 0 1" cone="${pi}" effort="0" velocity="10"/>
    <joint name="leg${i}_socket_joint" type="fixed">
      <parent link="plate"/>
      <child link="leg${i}_socket"/>
      <origin xyz="${bx} ${by} 0" rpy="${leg_rpy}"/>
    </joint>
  </xacro:macro>

  <xacro:macro name="rss_platform" params="g">
    <xacro:property name="h" value="${g.hexapod}"/>
    <xacro:property name="hb" value="${radians(h.base_half_angle_deg)}"/>
    <xacro:property name="ht" value="${radians(60.0-h.top_half_angle_deg)}"/>

    <!-- the floor under the carriage: the track along the aux axis (prismatic), or the turntable's
         pedestal (revolute), up to the carriage's underside -->
    <xacro:property name="c" value="${g.carriage}"/>
    <xacro:property name="under" value="${c.height-c.size[2]}"/>
    <link name="world">
      <xacro:if value="${g.aux.type == 'prismatic'}">
        <xacro:property name="a" value="${g.aux.axis}"/>
        <xacro:property name="track_rpy"
                        value="0 ${-asin(a[2]/sqrt(a[0]**2+a[1]**2+a[2]**2))} ${atan2(a[1], a[0])}"/>
        <xacro:rss_visual_box xyz="${0.5*(g.aux.lower+g.aux.upper)*a[0]} ${0.5*(g.aux.lower+g.aux.upper)*a[1]} ${under/2}"
                              rpy="${track_rpy}" size="${g.aux.upper-g.aux.lower+c.size[0]} ${0.5*c.size[1]} ${under}"
                              rgba="0.30 0.32 0.36 1"/>
      </xacro:if>
      <xacro:if value="${g.aux.type == 'revolute'}">
        <xacro:rss_visual_cylinder xyz="0 0 ${under/2}" rpy="0 0 0" radius="${0.45*c.size[0]}" length="${under}"
                                   rgba="0.30 0.32 0.36 1"/>
      </xacro:if>
    </link>
    <link name="carriage">
      <xacro:rss_box_inertial mass="${c.mass}" sx="${c.size[0]}" sy="${c.size[1]}" sz="${c.size[2]}"/>
      <xacro:rss_visual_box xyz="0 0 ${-c.size[2]/2}" rpy="0 0 0" size="${c.size[0]} ${c.size[1]} ${c.size[2]}"
                            rgba="0.20 0.36 0.62 1"/>
    </link>
    <xacro:if value="${g.aux.type == 'prismatic'}">
      <joint name="aux" type="prismatic">
        <parent link="world"/>
        <child link="carriage"/>
        <origin xyz="0 0 ${g.carriage.height}" rpy="0 0 0"/>
        <axis xyz="${g.aux.axis[0]} ${g.aux.axis[1]} ${g.aux.axis[2]}"/>
        <limit lower="${g.aux.lower}" upper="${g.aux.upper}" effort="${g.aux.effort}"
               velocity="${g.aux.velocity}"/>
      </joint>
    </xacro:if>
    <xacro:if value="${g.aux.type == 'revolute'}">
      <joint name="aux" type="revolute">
        <parent link="world"/>
        <child link="carriage"/>
        <origin xyz="0 0 ${g.carriage.height}" rpy="0 0 0"/>
        <axis xyz="${g.aux.axis[0]} ${g.aux.axis[1]} ${g.aux.axis[2]}"/>
        <limit lower="${radians(g.aux.lower_deg)}" upper="${radians(g.aux.upper_deg)}"
               effort="${g.aux.effort}" velocity="${radians(g.aux.velocity_deg)}"/>
      </joint>
    </xacro:if>

    <link name="plate">
      <xacro:rss_box_inertial mass="${g.plate.mass}" sx="${g.plate.size[0]}"
                              sy="${g.plate.size[1]}" sz="${g.plate.size[2]}"/>
      <xacro:rss_visual_box xyz="0 0 0" rpy="0 0 0" size="${g.plate.size[0]} ${g.plate.size[1]} ${g.plate.size[2]}"
                            rgba="0.85 0.55 0.15 1"/>
    </link>
    <!-- the top plate {P} at its neutral pose; the floating joint's q is its offset from there -->
    <joint name="plate_joint" type="floating">
      <parent link="carriage"/>
      <child link="plate"/>
      <origin xyz="0 0 ${h.neutral_height}" rpy="0 0 0"/>
    </joint>

    <link name="fts">
      <xacro:rss_small_inertial/>
      <!-- the sensor's body: up to the payload's mount flange -->
      <xacro:rss_visual_cylinder xyz="0 0 ${g.mount.xyz[2]/2}" rpy="0 0 0" radius="0.10"
                                 length="${g.mount.xyz[2]}" rgba="0.15 0.15 0.15 1"/>
    </link>
    <joint name="fts_joint" type="fixed">
      <parent link="plate"/>
      <child link="fts"/>
      <origin xyz="${g.sensor.xyz[0]} ${g.sensor.xyz[1]} ${g.sensor.xyz[2]}"
              rpy="${radians(g.sensor.rpy_deg[0])} ${radians(g.sensor.rpy_deg[1])} ${radians(g.sensor.rpy_deg[2])}"/>
    </joint>
    <link name="payload_mount"/>
    <joint name="payload_mount_joint" type="fixed">
      <parent link="fts"/>
      <child link="payload_mount"/>
      <origin xyz="${g.mount.xyz[0]} ${g.mount.xyz[1]} ${g.mount.xyz[2]}"
              rpy="${radians(g.mount.rpy_deg[0])} ${radians(g.mount.rpy_deg[1])} ${radians(g.mount.rpy_deg[2])}"/>
    </joint>

    <!-- legs 1..6 by base angle: pairs at 120 k -+ base_half_angle, tops at 120 k -+ (60 - top_half_angle) -->
    <xacro:rss_leg g="${g}" i="1" theta_a="${-hb}" theta_b="${-ht}"/>
    <xacro:rss_leg g="${g}" i="2" theta_a="${hb}" theta_b="${ht}"/>
    <xacro:rss_leg g="${g}" i="3" theta_a="${2*pi/3-hb}" theta_b="${2*pi/3-ht}"/>
    <xacro:rss_leg g="${g}" i="4" theta_a="${2*pi/3+hb}" theta_b="${2*pi/3+ht}"/>
    <xacro:rss_leg g="${g}" i="5" theta_a="${4*pi/3-hb}" theta_b="${4*pi/3-ht}"/>
    <xacro:rss_leg g="${g}" i="6" theta_a="${4*pi/3+hb}" theta_b="${4*pi/3+ht}"/>

    <rss_pin_platform name="${g.name}" aux_joint="aux" carriage_link="carriage" plate_joint="plate_joint"
                      plate_link="plate" sensor_frame="fts" mount_frame="payload_mount"
                      universal_cone="${radians(h.universal_cone_deg)}"
                      spherical_cone="${radians(h.spherical_cone_deg)}"
                      plate_yaw_limit="${radians(h.yaw_limit_deg)}">
      <xacro:macro name="rss_closure" params="i">
        <closure leg="${i}" universal="leg${i}_u1 leg${i}_u2" actuator="leg${i}_p"
                 spherical="leg${i}_s1 leg${i}_s2 leg${i}_s3" tip="leg${i}_tip" socket="leg${i}_socket"/>
      </xacro:macro>
      <xacro:rss_closure i="1"/><xacro:rss_closure i="2"/><xacro:rss_closure i="3"/>
      <xacro:rss_closure i="4"/><xacro:rss_closure i="5"/><xacro:rss_closure i="6"/>
    </rss_pin_platform>
  </xacro:macro>
</robot>
