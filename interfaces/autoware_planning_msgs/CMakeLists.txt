# autoware_planning_msgs holding only Trajectory and TrajectoryPoint (see SOURCES.md), written
# with plain ament_cmake: Autoware's own CMakeLists.txt uses ament_cmake_auto, which is not on
# PyPI. Same package name, interface names, field names and types, so the same type names and
# RIHS01 type hashes as Autoware's package.
cmake_minimum_required(VERSION 3.22)
project(autoware_planning_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Trajectory.msg"
  "msg/TrajectoryPoint.msg"
  DEPENDENCIES std_msgs geometry_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
