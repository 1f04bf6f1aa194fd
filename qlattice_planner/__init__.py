"""qlattice_planner: state-lattice trajectory planning by Grover search on Qiskit Aer.

A ROS-free, numpy-first core and a thin ROS adapter; each package owns one idea and
imports only the packages below it (its ``May import:`` line, checked by
``test/test_layers.py``). From the bottom up:

- ``results``    error codes (with their Nav2 codes), fidelity, the quantum accounting
- ``params``     every parameter declared once; defaults from config/planner.yaml
- ``lattice``    lattice model, motion primitives, V/P tables, trajectories
- ``maps``       map_server / Moving AI maps to lattice grids
- ``scenario``   scenario and primitive files
- ``classical``  exhaustive enumeration and A* (the reference)
- ``quantum``    boolean synthesis, the P/V/C oracle, Grover blocks, counting, bit-level runs
- ``noise``      noise specs and models, fake devices, error budgets, statistics
- ``backends``   Aer (statevector, MPS), emulators, noisy backends, any BackendV2; ``auto``
- ``planning``   iteration policies and the planning loop
- ``mapplan``    whole-map receding-horizon planning
- ``studies``    many runs, one report (t-sweep, noise sweep)
- ``server``     the planner server without ROS: jobs, worker process, map store, status
- ``plots``      every figure
- ``cli``        ``qlattice-plan``
- ``ros``        the ROS 2 node, its descriptors, conversions and clients
"""

__version__ = "0.1.0"
