"""qlattice_planner: state-lattice trajectory planning by Grover search on Qiskit Aer.

Layout (ROS-free core first, the ROS node is a thin adapter):

- ``lattice``   lattice model, motion primitives, V/P tables, trajectories
- ``scenario``  scenario and primitive files
- ``classical`` exhaustive enumeration and A* (the reference)
- ``quantum``   boolean synthesis, oracle, diffuser, bit-level verification
- ``backends``  Aer (statevector, MPS, compiled), ideal sampling, any BackendV2
- ``planning``  iteration policies and the planner loop
- ``maps``      map_server / Moving AI maps to lattices
- ``ros``       the ROS 2 node and demo client
"""

__version__ = "0.1.0"
