# nav2_msgs holding Nav2 Jazzy's planner actions (ComputePathToPose, ComputePathThroughPoses)
# and what planner_server's global costmap and is_path_valid serve (see SOURCES.md).
cmake_minimum_required(VERSION 3.22)
project(nav2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(nav_msgs REQUIRED)
find_package(std_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "action/ComputePathToPose.action"
  "action/ComputePathThroughPoses.action"
  "msg/CostmapMetaData.msg"
  "msg/Costmap.msg"
  "srv/GetCostmap.srv"
  "srv/ClearEntireCostmap.srv"
  "srv/ClearCostmapExceptRegion.srv"
  "srv/ClearCostmapAroundRobot.srv"
  "srv/IsPathValid.srv"
  DEPENDENCIES builtin_interfaces geometry_msgs nav_msgs std_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
