"""ROS 2 adapter of the planner: the planning node, message conversions and the demo client.

Importing this package does not import rclpy; the modules do:

- :mod:`.conversions`  messages <-> lattice objects (OccupancyGrid, poses, Path, markers)
- :mod:`.parameters`   ROS descriptors of the parameter declarations, validated settings
- :mod:`.costmap_server` the global costmap's topics and services (Nav2's names)
- :mod:`.node`         the ``qlattice_planner_node`` executable (a lifecycle planner server)
- :mod:`.client`       a separate-process test and demo client
- :mod:`.storm`        random lifecycle transitions with goals on both actions (test driver)
- :mod:`.demo_client`  the ``qlattice_planner_demo`` executable (reference scenario over DDS)

May import: results, params, lattice, maps, scenario, classical, quantum, noise, backends,
    planning, mapplan, server, plots, costmap
"""

#: Name of the node (and the top key of ``config/planner.yaml``).
NODE_NAME = "qlattice_planner"

__all__ = ["NODE_NAME"]
