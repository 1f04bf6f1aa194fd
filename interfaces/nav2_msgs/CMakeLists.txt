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

# Only the generators a Python client needs: rclpy uses the Python bindings
# (rosidl_generator_py) over the C type support (rosidl_typesupport_c, dispatching to the
# Fast DDS and introspection C type supports); the type descriptions and hashes come from
# rosidl_generator_type_description. The C++ generators and type supports, half of the
# build's CPU time (docs/benchmarks.md), serve no one here: their extensions, which the
# dependencies' package configurations register too, are dropped before the interfaces are
# generated. -DQLATTICE_CPP_INTERFACES=ON keeps them.
option(QLATTICE_CPP_INTERFACES "also build the C++ generators and type supports" OFF)
if(NOT QLATTICE_CPP_INTERFACES)
  list(FILTER AMENT_EXTENSIONS_rosidl_generate_idl_interfaces EXCLUDE REGEX
    "^rosidl_(generator_cpp|typesupport_cpp|typesupport_fastrtps_cpp|typesupport_introspection_cpp):")
endif()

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
