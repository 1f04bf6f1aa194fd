# Defaults of CommonRoad planning: `qlattice-plan commonroad`, the planner's functions and
# benchmarks/bench_commonroad.py read them here (qlattice_planner/commonroad/options.py
# declares each one's type and range). Not node parameters: the node plans on maps.
commonroad:
  planner: grover              # grover | astar
  depth: 3                     # lattice steps per Grover segment (3 qubits a step)
  timeout_s: 30.0              # one problem, every stage: loading, route, obstacles, search, checker
  horizon_steps: 200           # obstacle time steps read when the goal has no time limit
  vehicle_type: 2              # CommonRoad vehicle type: 1 Ford Escort, 2 BMW 320i, 3 VW Vanagon
  astar_max_expansions: 200000 # most expansions of one A* search
  seed: -1                     # seed of Grover's sampling (-1: random)
