# The crossing scenario with a slower car (issue 17): the same two-cell car along row 3,
# entering further left at 1 cell per step. It is on (0,3), which the cheapest route
# [4, 3] sweeps, during steps 1 and 2, so within depth 3 no wait lets that route cross
# behind it: the vehicle goes around, by (1,2), at a higher cost.
# Expected: 6 valid sequences of 512 over 6 paths in space (static reference: 16 over 12);
# A*: cost 5.236 (codes [6, 1, 0]; static optimum 5.162, [4, 3]).
name: crossing_slow
lattice: {width: 4, height: 8, classes: [low, high]}
primitives: ../primitives/paper_velocity.yaml
start: [0, 0, low]
goals: [[1, 5]]        # any velocity class
depth: 3
obstacles: []
step_duration_s: 1.0
moving_obstacles:
  - {name: car, cells: [[-2, 3], [-3, 3]], velocity: [1, 0]}
