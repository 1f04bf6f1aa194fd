<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>autoware_planning_msgs</name>
  <version>1.12.0</version>
  <description>
    Autoware's autoware_planning_msgs/msg/Trajectory and its TrajectoryPoint alone, with
    Autoware's field names and types (see SOURCES.md), for environments without Autoware (the
    ROS 2 PyPI wheels). Same type names and type hashes as Autoware's package. Built into the
    project's virtual environment by tools/build_interfaces.py; where a real
    autoware_planning_msgs is importable it is used instead.
  </description>
  <maintainer email="dev@qlattice.invalid">qlattice_planner developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
