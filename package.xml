<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>qlattice_planner</name>
  <version>0.1.0</version>
  <description>State-lattice trajectory planning by Grover search, simulated on Qiskit Aer, as a ROS 2 planning node.</description>
  <maintainer email="dev@qlattice.invalid">qlattice_planner developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>autoware_perception_msgs</exec_depend>
  <exec_depend>autoware_planning_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>nav2_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- qiskit, qiskit-aer and qiskit-ibm-runtime have no rosdep keys:
       pip install "qiskit>=2,<3" qiskit-aer qiskit-ibm-runtime
       Optional, for the fault-tolerant estimates of resources and advantage (no rosdep key
       either): pip install "qdk[qiskit]>=1.31,<2"
       Optional, for studies on more than one worker or a cluster (qlattice_planner.tasks):
       pip install "dask[distributed]>=2024.1"
       Optional, for qlattice-plan commonroad (no rosdep keys): pip install commonroad-io==2024.3
       commonroad-drivability-checker==2025.4.0 triangle commonroad-route-planner
       commonroad-vehicle-models (imported as commonroad, commonroad-dc, commonroad-route-planner,
       vehiclemodels; shapely comes with them) -->

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
    <rosdoc2>rosdoc2.yaml</rosdoc2>
  </export>
</package>
