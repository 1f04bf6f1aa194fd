# A cart crossing the lse_arena test map (test/data/maps/lse_arena) from left to right while
# the vehicle drives from (0.5, 0.5) to (3.4, 2.4): a 0.6 m x 0.4 m box along y = 1.2 m at
# 0.4 m/s, entering at x = -0.3 m at t = 0, and a disc of radius 0.2 m coming down
# from (2.5, 3.0) along a predicted path, from 2 s on.
#
#   qlattice-plan plan --map test/data/maps/lse_arena/lse_arena.yaml --start 0.5,0.5,0 \
#       --goal 3.4,2.4,1.57 --moving-obstacles config/moving/lse_crossing.yaml --plot out.png
moving_obstacles:
  - name: cart
    shape: box
    size: [0.6, 0.4]             # length (along its motion), width, metres
    position: [-0.3, 1.2]        # metres, at start_time_s
    velocity: [0.4, 0.0]         # m/s
    start_time_s: 0.0
  - name: walker
    shape: disc
    radius: 0.2
    path: [[2.5, 3.0], [2.5, 2.6], [2.5, 2.2], [2.5, 1.8], [2.5, 1.4]]
    time_step_s: 1.0             # seconds between the poses
    start_time_s: 2.0            # the first pose's time (absent before)
