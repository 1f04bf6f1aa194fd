"""Studies built on the planner: many runs, one report (ROS-free).

- :mod:`.noise_sweep`  P(valid) against t, the two-qubit error and fake devices, and the
                       threshold where Grover planning stops beating random

May import: results, params, lattice, scenario, classical, quantum, noise, backends, planning
"""
