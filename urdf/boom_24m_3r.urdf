<?xml version="1.0"?>
<!-- boomkit: the 24m-3R mobile concrete pump boom of Qiu et al., Processes 2020, 8(1), 81.
     Slewing joint about the vertical axis, then three luffing joints about parallel
     horizontal axes (axis 0 -1 0: positive angles luff up). The base frame origin lies on
     the joint-1 axis, as in the paper's D-H frames. Link masses are the paper's
     equivalent density 7000 kg/m^3 x section area A x length, uniform along each link.
     <beam>: EI about the luffing joint axis and EI_lateral about the other transverse axis
     [N m^2], EA = 2.06e11 Pa x A [N], A [m^2]. Visual boxes are plausible sections,
     height x width in metres. -->
<robot name="boom_24m_3r">
  <material name="boom_yellow"><color rgba="0.95 0.75 0.1 1"/></material>
  <material name="dark_grey"><color rgba="0.3 0.3 0.3 1"/></material>
  <link name="base_link">
    <visual><origin xyz="0 0 -1.6"/><geometry><box size="2.4 2.4 0.4"/></geometry><material name="dark_grey"/></visual>
  </link>
  <joint name="slew" type="revolute">
    <parent link="base_link"/><child link="turret"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2831853072" upper="6.2831853072" effort="1e6" velocity="0.5"/>
  </joint>
  <link name="turret">
    <inertial><origin xyz="0 0 -0.7"/><mass value="1500"/><inertia ixx="450" ixy="0" ixz="0" iyy="450" iyz="0" izz="540"/></inertial>
    <visual><origin xyz="0 0 -0.7"/><geometry><cylinder radius="0.6" length="1.4"/></geometry><material name="dark_grey"/></visual>
  </link>
  <joint name="j1" type="revolute">
    <parent link="turret"/><child link="boom1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0.0000000000" upper="1.5707963268" effort="2e6" velocity="0.2"/>
  </joint>
  <link name="boom1">
    <inertial><origin xyz="5.602 0 0"/><mass value="1537.1888"/><inertia ixx="66.6115" ixy="0" ixz="0" iyy="16126.3423" iyz="0" izz="16100.7225"/></inertial>
    <visual><origin xyz="5.602 0 0"/><geometry><box size="11.204 0.4 0.6"/></geometry><material name="boom_yellow"/></visual>
    <beam EI="2.28e+08" EI_lateral="1.22e+08" EA="4.038e+09" A="0.0196"/>
  </link>
  <joint name="j2" type="revolute">
    <parent link="boom1"/><child link="boom2"/>
    <origin xyz="11.204 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-3.1415926536" upper="0.0000000000" effort="2e6" velocity="0.2"/>
  </joint>
  <link name="boom2">
    <inertial><origin xyz="3.9 0 0"/><mass value="658.6944"/><inertia ixx="18.9924" ixy="0" ixz="0" iyy="3352.2275" iyz="0" izz="3345.9260"/></inertial>
    <visual><origin xyz="3.9 0 0"/><geometry><box size="7.8 0.34 0.48"/></geometry><material name="boom_yellow"/></visual>
    <beam EI="2.74e+07" EI_lateral="1.47e+07" EA="2.485e+09" A="0.012064"/>
  </link>
  <joint name="j3" type="revolute">
    <parent link="boom2"/><child link="boom3"/>
    <origin xyz="7.8 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-3.1415926536" upper="0.6981317008" effort="2e6" velocity="0.2"/>
  </joint>
  <link name="boom3">
    <inertial><origin xyz="2.491 0 0"/><mass value="229.3314"/><inertia ixx="3.7687" ixy="0" ixz="0" iyy="476.8168" iyz="0" izz="475.6319"/></inertial>
    <visual><origin xyz="2.491 0 0"/><geometry><box size="4.982 0.26 0.36"/></geometry><material name="boom_yellow"/></visual>
    <beam EI="1e+07" EI_lateral="5.4e+06" EA="1.355e+09" A="0.006576"/>
  </link>
  <joint name="end_outlet_joint" type="fixed">
    <parent link="boom3"/><child link="end_outlet"/>
    <origin xyz="4.982 0 0" rpy="0 0 0"/>
  </joint>
  <link name="end_outlet"/>
</robot>
