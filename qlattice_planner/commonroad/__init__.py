"""CommonRoad scenarios in, checked solutions out: the road lattice of a planning problem,
the classical A* and receding-horizon Grover segments on it, the solution file and the
drivability checker's verdict (the ``commonroad`` extra; nothing here imports CommonRoad
packages at import time).

May import: results, params, lattice, scenario, classical, quantum, backends, planning, vehicle

- :mod:`.options`   the settings and their defaults (``config/commonroad.yaml``)
- :mod:`.problem`   commonroad-io scenario and planning problem -> RoadProblem
- :mod:`.frenet`    the route's reference path and road-aligned coordinates
- :mod:`.lattice`   configurations (station, lateral, speed class), validity per step, goal
- :mod:`.astar`     classical space-time A* on the lattice
- :mod:`.grover`    Grover segments through the project's oracle and search
- :mod:`.solution`  KS states, solution XML, the checker's verdict, JB1 cost
- :mod:`.planner`   one problem planned and checked: CommonRoadResult
- :mod:`.plot`      time-sliced figure of scenario, trajectory and traffic
"""
