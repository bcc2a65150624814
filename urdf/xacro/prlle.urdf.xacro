<?xml version="1.0"?>
<!-- prlle-pin: child and paediatric exoskeleton legs under a fixed pelvis. World z up.
     Rendered by prlle_pin.urdf.build_urdf(params, kind); `params` is the model description
     (a Python literal) that it prepares from a ModelParameters. -->
<robot name="prlle" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="params" default="{}"/>
  <xacro:property name="P" value="${$(arg params)}"/>
  <xacro:include filename="macros.urdf.xacro"/>

  <material name="exoskeleton"><color rgba="0.25 0.45 0.75 1.0"/></material>
  <material name="child"><color rgba="0.95 0.75 0.6 1.0"/></material>
  <material name="lumped"><color rgba="0.55 0.6 0.55 1.0"/></material>
  <material name="pelvis"><color rgba="0.4 0.4 0.4 1.0"/></material>

  <link name="world"/>
  <joint name="pelvis_joint" type="fixed">
    <parent link="world"/>
    <child link="pelvis"/>
    <origin xyz="0 0 ${P['hip_height']}" rpy="0 0 0"/>
  </joint>
  <link name="pelvis">
    <visual>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><box size="${P['pelvis_size'][0]} ${P['pelvis_size'][1]} ${P['pelvis_size'][2]}"/></geometry>
      <material name="pelvis"/>
    </visual>
  </link>

  <xacro:leg_trees trees="${P['trees']}"/>
</robot>
