"""The benchmarks: scripts that print markdown tables recorded in ``docs/benchmarks.md``.

A package so that its scripts share :mod:`benchmarks.common` without editing ``sys.path``:
run each from the repository root as a module, e.g. ``python -m benchmarks.bench_grover
--help``, or all of them with ``python -m benchmarks.run_all``.
"""
