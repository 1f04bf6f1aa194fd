"""Studies built on the planner: many runs, one report (ROS-free).

- :mod:`.noise_sweep`  P(valid) against t under one noise model: a point, a task
- :mod:`.noise_report` the whole sweep: P2 grid and fake devices as tasks, the threshold
                       where Grover planning stops beating random (in rounds), the report
- :mod:`.t_sweep`      valid shots against the Grover iteration count
- :mod:`.costs`        what a plan costs on a quantum computer: gates, expected oracle
                       calls, the fault-tolerant estimate
- :mod:`.advantage`    Grover against A* and random sampling in time as problems grow,
                       each point an independent task

May import: results, params, lattice, maps, scenario, classical, quantum, noise, backends,
    planning, tasks
"""
