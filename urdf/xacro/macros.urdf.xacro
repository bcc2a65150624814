<?xml version="1.0"?>
<!-- prlle-pin xacro macros: a D-H link (revolute joint, body, distal D-H frame), its visual,
     a brace frame, and recursion over lists. All numbers come from prlle_pin.urdf. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">

  <xacro:macro name="vec" params="v">${v[0]} ${v[1]} ${v[2]}</xacro:macro>

  <xacro:macro name="visual_geometry" params="vis material">
    <visual>
      <origin xyz="${vis['xyz'][0]} ${vis['xyz'][1]} ${vis['xyz'][2]}"
              rpy="${vis['rpy'][0]} ${vis['rpy'][1]} ${vis['rpy'][2]}"/>
      <geometry>
        <xacro:if value="${vis['type'] == 'cylinder'}">
          <cylinder radius="${vis['radius']}" length="${vis['length']}"/>
        </xacro:if>
        <xacro:if value="${vis['type'] == 'box'}">
          <box size="${vis['size'][0]} ${vis['size'][1]} ${vis['size'][2]}"/>
        </xacro:if>
        <xacro:if value="${vis['type'] == 'sphere'}">
          <sphere radius="${vis['radius']}"/>
        </xacro:if>
      </geometry>
      <material name="${material}"/>
    </visual>
  </xacro:macro>

  <xacro:macro name="visuals" params="items material">
    <xacro:if value="${len(items) > 0}">
      <xacro:visual_geometry vis="${items[0]}" material="${material}"/>
      <xacro:visuals items="${items[1:]}" material="${material}"/>
    </xacro:if>
  </xacro:macro>

  <!-- One D-H link i: revolute joint about z_{i-1} (after the constant theta offset), the body
       in the joint frame, and a fixed joint to D-H frame i = Tz(d) Tx(a) Rx(alpha). -->
  <xacro:macro name="dh_link" params="prefix parent link material">
    <joint name="${prefix}${link['joint']}" type="revolute">
      <parent link="${parent}"/>
      <child link="${prefix}${link['name']}"/>
      <origin xyz="0 0 0" rpy="0 0 ${link['offset']}"/>
      <axis xyz="0 0 1"/>
      <limit lower="${link['lower']}" upper="${link['upper']}" effort="${link['effort']}"
             velocity="${link['velocity']}"/>
    </joint>
    <link name="${prefix}${link['name']}">
      <xacro:if value="${link['mass'] > 0}">
        <inertial>
          <origin xyz="${link['com'][0]} ${link['com'][1]} ${link['com'][2]}"
                  rpy="${link['alpha']} 0 0"/>
          <mass value="${link['mass']}"/>
          <inertia ixx="${link['I'][0]}" iyy="${link['I'][1]}" izz="${link['I'][2]}"
                   ixy="${link['I'][3]}" ixz="${link['I'][4]}" iyz="${link['I'][5]}"/>
        </inertial>
      </xacro:if>
      <xacro:visuals items="${link['visuals']}" material="${material}"/>
    </link>
    <joint name="${prefix}dh${link['index']}_joint" type="fixed">
      <parent link="${prefix}${link['name']}"/>
      <child link="${prefix}dh${link['index']}"/>
      <origin xyz="${link['a']} 0 ${link['d']}" rpy="${link['alpha']} 0 0"/>
    </joint>
    <link name="${prefix}dh${link['index']}"/>
  </xacro:macro>

  <!-- A chain of D-H links, each one's D-H frame the next one's parent. -->
  <xacro:macro name="dh_chain" params="prefix parent links material">
    <xacro:if value="${len(links) > 0}">
      <xacro:dh_link prefix="${prefix}" parent="${parent}" link="${links[0]}" material="${material}"/>
      <xacro:dh_chain prefix="${prefix}" parent="${prefix}dh${links[0]['index']}"
                      links="${links[1:]}" material="${material}"/>
    </xacro:if>
  </xacro:macro>

  <!-- A brace frame rigidly attached to a segment (its axes: x along the segment). -->
  <xacro:macro name="brace" params="prefix brace">
    <joint name="${prefix}${brace['name']}_joint" type="fixed">
      <parent link="${prefix}${brace['parent']}"/>
      <child link="${prefix}${brace['name']}"/>
      <origin xyz="${brace['xyz'][0]} ${brace['xyz'][1]} ${brace['xyz'][2]}"
              rpy="${brace['rpy'][0]} ${brace['rpy'][1]} ${brace['rpy'][2]}"/>
    </joint>
    <link name="${prefix}${brace['name']}"/>
  </xacro:macro>

  <xacro:macro name="braces" params="prefix items">
    <xacro:if value="${len(items) > 0}">
      <xacro:brace prefix="${prefix}" brace="${items[0]}"/>
      <xacro:braces prefix="${prefix}" items="${items[1:]}"/>
    </xacro:if>
  </xacro:macro>

  <!-- One leg tree (exoskeleton, child or lumped) hanging from the pelvis at D-H frame 0. -->
  <xacro:macro name="leg_tree" params="tree">
    <joint name="${tree['prefix']}dh0_joint" type="fixed">
      <parent link="pelvis"/>
      <child link="${tree['prefix']}dh0"/>
      <origin xyz="${tree['base_xyz'][0]} ${tree['base_xyz'][1]} ${tree['base_xyz'][2]}"
              rpy="${tree['base_rpy'][0]} ${tree['base_rpy'][1]} ${tree['base_rpy'][2]}"/>
    </joint>
    <link name="${tree['prefix']}dh0"/>
    <xacro:dh_chain prefix="${tree['prefix']}" parent="${tree['prefix']}dh0"
                    links="${tree['links']}" material="${tree['material']}"/>
    <xacro:braces prefix="${tree['prefix']}" items="${tree['braces']}"/>
  </xacro:macro>

  <xacro:macro name="leg_trees" params="trees">
    <xacro:if value="${len(trees) > 0}">
      <xacro:leg_tree tree="${trees[0]}"/>
      <xacro:leg_trees trees="${trees[1:]}"/>
    </xacro:if>
  </xacro:macro>
</robot>
