# The qlattice_planner node in Nav2's planner_server shape (Nav2 mode): drop it into a Nav2
# bringup in place of nav2_planner's planner_server (README, "Replacing planner_server").
#
#   qlattice_planner_node --ros-args -r __node:=planner_server \
#       --params-file config/nav2_params.yaml
#
# Node-level parameters (interfaces, the map's lattice grid) sit at the top level; the
# planner's parameters under its id, with Nav2's names where Nav2 has one (tolerance,
# max_planning_time, lattice_filepath, allow_unknown). Every parameter not given has its
# config/planner.yaml default. Nav2 mode differs from the flat file in two defaults:
# goal_topic is off (bt_navigator consumes goal_pose) and the planner id comes from
# planner_plugins. As Nav2's planner_server, the node hosts the global costmap (the
# global_costmap block, Nav2's names): it builds it from map_topic (map_server's map; a
# standalone costmap's global_costmap/costmap is read back, not inflated again), publishes
# global_costmap/costmap and costmap_raw, serves get_costmap, the three clearing services and
# is_path_valid, and the planners plan on it.
/**/planner_server:           # any namespace (Nav2's own file says planner_server:)
  ros__parameters:
    autostart: false                  # nav2_lifecycle_manager configures and activates it
    expected_planner_frequency: 20.0  # as Nav2's bringup: slower action requests are warned about
    planner_plugins: ["GridBased"]
    map_topic: map
    map_frame: map
    lattice_resolution: 0.1
    global_costmap:                   # Nav2 bringup's global costmap (nav2_params.yaml, Jazzy)
      resolution: 0.05
      robot_radius: 0.22
      footprint: "[]"                 # e.g. "[[0.3, 0.2], [0.3, -0.2], [-0.3, -0.2], [-0.3, 0.2]]"
      plugins: ["static_layer", "inflation_layer"]
      track_unknown_space: true
      publish_frequency: 1.0
      inflation_layer:
        cost_scaling_factor: 3.0
        inflation_radius: 0.55
    GridBased:
      plugin: "qlattice_planner::GroverLatticePlanner"
      lattice_filepath: primitives/nav2/5cm_resolution_0.5m_turning_radius_diff.json
      tolerance: 0.25
      allow_unknown: false
      max_planning_time: 5.0
      depth: 4
      backend: auto
      iteration_policy: bbht
    # A second planner id, Nav2 style, for A/B against the Grover planner: the classical
    # lattice A* on the same lattice, primitives, costs and goal region. Add its id to
    # planner_plugins (["GridBased", "LatticeAStar"]) and give it its plugin; with two
    # planners a goal must name one (an empty planner_id is INVALID_PLANNER, Nav2's rule).
    # LatticeAStar:
    #   plugin: "qlattice_planner::LatticeAStarPlanner"
    #   lattice_filepath: primitives/nav2/5cm_resolution_0.5m_turning_radius_diff.json
    #   tolerance: 0.25
    #   max_planning_time: 5.0
