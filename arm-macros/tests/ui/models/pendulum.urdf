<?xml version="1.0"?>
<!-- A point-mass pendulum as URDF (for the macro's unit test): 0.5 kg at 0.4 m, axis z. -->
<robot name="urdf_pendulum">
  <link name="base"/>
  <link name="bob">
    <inertial>
      <origin xyz="0.4 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="pivot" type="continuous">
    <parent link="base"/>
    <child link="bob"/>
    <axis xyz="0 0 1"/>
  </joint>
</robot>
