# autoware_perception_msgs holding only the messages of PredictedObjects (see SOURCES.md),
# written with plain ament_cmake: Autoware's own CMakeLists.txt uses ament_cmake_auto, which is
# not on PyPI. Same package name, interface names and definitions, so the same type names and
# RIHS01 type hashes as Autoware's package.
cmake_minimum_required(VERSION 3.22)
project(autoware_perception_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)
find_package(unique_identifier_msgs REQUIRED)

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
  "msg/ObjectClassification.msg"
  "msg/PredictedObject.msg"
  "msg/PredictedObjectKinematics.msg"
  "msg/PredictedObjects.msg"
  "msg/PredictedPath.msg"
  "msg/Shape.msg"
  DEPENDENCIES std_msgs geometry_msgs builtin_interfaces unique_identifier_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
