"""Environment variables the package reads (each named once, here)."""

#: The most threads one process may give Aer; a study's worker processes set it so that
#: workers x threads fit the cores (:mod:`qlattice_planner.tasks`).
AER_THREADS_ENV = "QLATTICE_AER_THREADS"
