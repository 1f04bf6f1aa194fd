# Parameters of the qlattice_planner node, every one with its default.
#
#   ros2 run qlattice_planner qlattice_planner_node --ros-args --params-file config/planner.yaml
#
# This file is the one source of the defaults: the node declares its parameters with
# these values, and qlattice-plan and PlannerConfig take theirs from here. The defaults
# plan on real maps (a Nav2 heading lattice, receding-horizon Grover segments; the table
# behind them is in docs/benchmarks.md). config/reference.yaml, given after this file,
# switches to the paper's reference scenario (4x8 map, velocity classes, depth 3).
# Nav2 names are accepted as aliases: tolerance (goal_tolerance), lattice_filepath
# (primitives_file), max_planning_time (planning_timeout); allow_unknown is shared.
/**/qlattice_planner:
  ros__parameters:
    # lifecycle and interfaces
    autostart: true                   # configure and activate at start (false: lifecycle manager)
    startup_timeout: 120.0            # s configure/activate wait for a warm planning process,
                                      # then fail (active means ready)
    planner_id: GridBased             # ComputePathToPose planner_id of the Grover planner ("" also);
                                      # LatticeAStar: the classical lattice A* (same lattice)
    map_topic: map                    # OccupancyGrid: map_server map or global_costmap/costmap
    map_frame: map                    # frame of map, start and goal (no tf2 in this node)
    goal_topic: goal_pose             # PoseStamped goals planned from the last start ("": off);
                                      # off by default in Nav2 mode (planner_plugins given)
    predicted_objects_topic: perception/object_recognition/objects
                                      # Autoware PredictedObjects (moving obstacles; "": off)
    predicted_objects_max_age: 1.0    # predictions older than this (s) are dropped
    trajectory_topic: planning/scenario_planning/trajectory
                                      # Autoware Trajectory of every published plan ("": off)
    expected_planner_frequency: 1.0   # Nav2's: action requests slower than 1/this are warned
                                      # about (0.0: no warnings, warned at configure)
    # the lattice
    primitives_file: primitives/nav2/5cm_resolution_0.5m_turning_radius_diff.json
                                      # relative: to the package's config folder
    depth: 4                          # primitive steps d of each Grover search (segment), 1..16
    lattice_resolution: 0.1           # lattice cell size (m), at least the map resolution
    occupied_threshold: 65            # map values >= this are occupied (0..100)
    allow_unknown: false              # unknown map cells (-1) free instead of occupied
    robot_radius: 0.1                 # obstacle inflation radius (m); Nav2 costmap_2d's default; node:
                                      # deprecated, global_costmap.robot_radius is used at this default
    map_type: auto                    # occupancy | costmap (Nav2 costmap: inflated already, >= 99
                                      # blocks, robot_radius not applied again) | auto (by values)
    step_duration: 1.0                # seconds per primitive step (waits too): Path stamps,
                                      # moving obstacles per step
    cost_weight: 0.0                  # weight of map costs (values 1..occupied_threshold-1)
                                      # in primitive and path costs; 0.0: ignored
    start_class: ""                   # class of the start, "": nearest heading to the start yaw
                                      # (Nav2 lattice files), else the first class
    # the goal and the whole-map plan
    goal_tolerance: 0.25              # goal position tolerance (m), Nav2's 'tolerance'
    goal_yaw_tolerance: 0.0           # heading lattices: goal classes within this (rad) of the goal
                                      # yaw, always the nearest one (0.0: the nearest only)
    max_segments: 400                 # segments before a plan gives up
    planning_timeout: 5.0             # seconds per request, end to end, 0.0: no limit
    smooth_path: true                 # Nav2-like smoother on the path, never into an obstacle
    lattice_fallback: true            # no segment lowers the grid cost-to-go: switch to the exact
                                      # lattice cost-to-go (classical, reported) instead of failing
    reachability_check_max_configs: 250000
                                      # maps up to this many free (cell, class) configurations:
                                      # exact lattice cost-to-go first, unreachable goal at once
    final_approach: 1.5               # within this (m) of the goal: descend the exact lattice
                                      # cost-to-go of a box around it (classical); 0.0: never
    resolution_policy: rescale        # primitives made for another cell size: rescale | refuse
    # the quantum search
    backend: auto                     # auto | aer-statevector | aer-mps | emulated-oracle | ideal
    auto_emulator: ideal              # auto beyond gate level: ideal (marked set from the V/P
                                      # tables, width from the layout, no synthesis) or
                                      # emulated-oracle (synthesised oracle run bit by bit)
    device: auto                      # CPU | GPU | auto (GPU when the installed Aer has one)
    iteration_policy: bbht            # bbht | counting | adaptive | fixed | optimal | schedule
    iterations: 1                     # Grover iterations of the 'fixed' policy
    schedule: [1, 2, 4]               # iterations per attempt of the 'schedule' policy
    bbht_lambda: 1.2                  # growth factor of BBHT's iteration range (> 1)
    candidate_shots: 32               # map plans, bbht: shots at the successful iteration count
    max_attempts: 5                   # attempts before giving up when no sample is valid
    shots: 1000                       # measurements per attempt of fixed, optimal, schedule
                                      # (bbht, counting, adaptive: one per round)
    seed: -1                          # sampling seed, -1: random
    max_qubits: 36                    # widest full gate-level circuit planned, on every backend
                                      # (segments of the Nav2 diff lattice at depth 4: 18-23)
    gate_level_max_qubits: 20         # auto: gate-level statevector up to this circuit width
    gate_level_max_seconds: 2.0       # auto: ... and when the run's time estimate (for bbht and
                                      # adaptive: BBHT's whole range, sqrt(N) iterations) is
                                      # within this; 0.0: width alone decides
    max_memory_mb: 0                  # memory limit of the planning process and every estimate;
                                      # 0: 75 % of the free memory
    counting_qubits: 0                # phase bits of 'counting'; 0: ceil(log2 sqrt(N)) + 2
    noise_model: ""                   # gate-level noise: "" none, depolarizing:P1,P2, readout:P,
                                      # device:NAME (offline fake IBM device); terms joined by ';'
    # the global costmap the node hosts (Nav2's planner_server shape; the planners plan on it):
    # global_costmap/costmap and costmap_raw, get_costmap, the clearing services, is_path_valid
    global_costmap:
      resolution: 0.05                # without a map only: a static map sets size and resolution
      robot_radius: 0.1               # round robot (m), when footprint is "[]" (costmap_2d's default):
                                      # the planners' disc too
      footprint: "[]"                 # polygon "[[x, y], ...]" (m), robot frame; "[]": robot_radius
      footprint_padding: 0.01         # moves the footprint's points away from the centre (m)
      plugins: ["static_layer", "inflation_layer"]
      track_unknown_space: true       # unknown map cells stay unknown (Nav2's global costmap)
      lethal_cost_threshold: 100      # map values >= this are lethal
      unknown_cost_value: 255         # map value read as unknown (-1 as unsigned char)
      trinary_costmap: true           # other map values are free
      publish_frequency: 1.0          # Hz: a changed costmap is published at most this often
      inflation_layer:
        inflation_radius: 0.55        # costs inflated up to this distance from obstacles (m)
        cost_scaling_factor: 3.0      # 252 exp(-factor (d - inscribed)) beyond the inscribed radius
        inflate_unknown: false
        inflate_around_unknown: false
