"""Noise as the backends simulate it: specs, Aer models, fake devices, budgets, statistics.

- :mod:`.spec`: ``--noise`` terms and the ``noise_model`` parameter -> :class:`NoiseSpec`;
- :mod:`.devices`: offline fake IBM devices by name;
- :mod:`.model`: Aer noise models, readout errors applied exactly;
- :mod:`.circuits`: the circuits noisy runs simulate (cx + u, or a device);
- :mod:`.budget`: the error budget prod(1 - p) beside the measurement;
- :mod:`.stats`: P(valid) estimates and the verdict "beats random";
- :mod:`.errors`: :class:`NoiseSpecError`.

The noisy backends themselves live in :mod:`qlattice_planner.backends.noisy`, the
noise sweep in :mod:`qlattice_planner.studies.noise_sweep`.

May import: results, lattice, scenario, classical, quantum
"""

from .spec import NoiseSpec, NoiseSpecError, parse_noise

__all__ = ["NoiseSpec", "NoiseSpecError", "parse_noise"]
