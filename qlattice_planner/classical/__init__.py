"""Classical reference: exhaustive enumeration and A* over the same tables.

Owns the classical answers the quantum planner is checked and measured against:
every valid code sequence of a scenario, depth-bounded A* over its tables, and the
unbounded (x, y, class) lattice A* over a whole grid.

- :mod:`.spacetime_astar` the spatiotemporal lattice A* of whole maps among moving obstacles
- :mod:`.enumerate`      all sequences, packed codes
- :mod:`~qlattice_planner.classical.astar` depth-bounded A* on a scenario
- :mod:`.lattice_astar`  whole-grid lattice A* (the optimum of whole-map plans)

May import: lattice, scenario
"""

from .astar import SearchResult, astar
from .enumerate import Enumeration, enumerate_sequences, pack_codes, unpack_codes

__all__ = ["Enumeration", "SearchResult", "astar", "enumerate_sequences", "pack_codes",
           "unpack_codes"]
