<?xml version="1.0"?>
<!-- Top level: `geometry` names the YAML file (relative to this folder). rss_pin/platform/urdf.py expands it. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="rss_$(arg name)">
  <xacro:arg name="name" default="slide"/>
  <xacro:arg name="geometry" default="slide.yaml"/>
  <xacro:include filename="rss_platform.xacro"/>
  <xacro:rss_platform g="${xacro.load_yaml('$(arg geometry)')}"/>
</robot>
