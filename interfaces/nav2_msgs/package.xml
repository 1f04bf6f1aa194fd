<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>nav2_msgs</name>
  <version>1.3.13</version>
  <description>
    Nav2 Jazzy's planner actions nav2_msgs/action/ComputePathToPose and ComputePathThroughPoses,
    from their unchanged definitions (see SOURCES.md), and the messages and services of
    planner_server's global costmap and is_path_valid (Costmap, CostmapMetaData, GetCostmap,
    ClearEntireCostmap, ClearCostmapExceptRegion, ClearCostmapAroundRobot, IsPathValid: written
    here with Jazzy's fields), for environments without Nav2 (the ROS 2 PyPI wheels). Same type name and type
    hashes as Nav2 Jazzy's nav2_msgs. Built into the project's virtual environment by
    tools/build_interfaces.py; on a ROS 2 install with Nav2 the real nav2_msgs is used instead.
  </description>
  <maintainer email="dev@qlattice.invalid">qlattice_planner developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>action_msgs</depend>
  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
