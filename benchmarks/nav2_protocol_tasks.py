"""The tasks of ``bench_nav2_protocol.py``: one planner on one pair, typed in and out.

A :class:`PairJob` names the map (its file and how it is read), the pair, the planner, the
timeout and the pair's own seed (:func:`qlattice_planner.tasks.task_seed` of the run's seed
and the job's key), so its :class:`PairRow` is the same on any worker and in any order but
for the measured times. A worker builds each map's costmap, lattice grid and plan options
once (:func:`prepared`) for every pair it plans on it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from benchmarks.nav2_protocol_metrics import costmap_map, nav2_costmap, planners, record, setup
from qlattice_planner.tasks import Codec


@dataclass(frozen=True)
class PairJob:
    """One planner on one start/goal pair of one map."""

    map: str
    band: str
    pair: int
    planner: str
    yaml: str
    costmap: bool
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    timeout_s: float | None
    seed: int

    @property
    def key(self) -> str:
        return job_key(self.map, self.band, self.pair, self.planner)


def job_key(map_name: str, band: str, pair: int, planner: str) -> str:
    return f"{map_name}/{band}/{pair:03d}/{planner}"


@dataclass(frozen=True)
class PairRow:
    """What one planner did on one pair (``process_data.py``'s columns and ours).

    ``time_s`` and ``cost_to_go_s`` are measurements (:data:`MEASURED`); every other field
    is a function of the job.
    """

    map: str
    band: str
    pair: int
    planner: str
    start: tuple[float, ...]
    goal: tuple[float, ...]
    distance_m: float
    reached: bool
    status: str
    message: str = ""
    length_m: float = math.nan
    time_s: float = math.nan
    cost_to_go_s: float = math.nan
    avg_cost: float = math.nan
    max_cost: float = math.nan
    loops: int = 0
    segments: int = 0
    oracle_calls: int = 0
    gate_level_oracle_calls: int = 0
    raw_length_m: float = math.nan
    expansions: int = 0
    path: tuple[tuple[float, ...], ...] = ()

    def to_dict(self, measured: bool = True) -> dict[str, Any]:
        out = asdict(self)
        if not measured:
            for name in MEASURED:
                out.pop(name)
        return out

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PairRow:
        known = {f.name for f in fields(cls)}
        values = {k: v for k, v in d.items() if k in known}
        values["start"], values["goal"] = tuple(values["start"]), tuple(values["goal"])
        values["path"] = tuple(tuple(p) for p in values.get("path", ()))
        return cls(**values)


#: Fields that are measurements, not functions of the job.
MEASURED = ("time_s", "cost_to_go_s")
ROW_CODEC: Codec[PairRow] = Codec(encode=PairRow.to_dict, decode=PairRow.from_dict)

#: Maps prepared in this process: (yaml, costmap) -> (map, Nav2 costmap, grid, options).
_PREPARED: dict[tuple[str, bool], tuple[Any, Any, Any, Any]] = {}
#: Whether this process warmed up (server.process: a tiny aer-statevector and ideal plan).
_WARM: list[bool] = []


def prepared(yaml: str, costmap: bool) -> tuple[Any, Any, Any, Any]:
    """The map, its Nav2 global costmap, the lattice grid and the default plan options
    (memoised per process: a worker builds each map once); the first call warms the
    process up as the node's planning processes are before their first job."""
    key = (yaml, costmap)
    if not _WARM:   # as the node's planning process before its first job: no pair pays
        from qlattice_planner.server.process import warm_up  # Qiskit's plugins (~1.4 s)
        warm_up()
        _WARM.append(True)
    if key not in _PREPARED:
        from qlattice_planner.maps import load_map_yaml
        map_data = load_map_yaml(yaml)
        cost = nav2_costmap(map_data)
        grid, options, _ = setup(costmap_map(map_data, cost) if costmap
                                       else map_data, costmap)
        _PREPARED.clear()   # one map at a time: they are large
        _PREPARED[key] = (map_data, cost, grid, options)
    return _PREPARED[key]


def plan_pair(job: PairJob) -> PairRow:
    """The task: plan ``job`` with its planner and measure the path as Nav2 does."""
    from qlattice_planner.mapplan import MapPlanError, Pose2D
    map_data, cost, grid, options = prepared(job.yaml, job.costmap)
    opts = replace(options, timeout_s=job.timeout_s,
                   config=replace(options.config, seed=job.seed))
    base = {"map": job.map, "band": job.band, "pair": job.pair, "planner": job.planner,
            "start": tuple(job.start), "goal": tuple(job.goal),
            "distance_m": math.dist(job.start[:2], job.goal[:2])}
    try:
        result = planners()[job.planner](grid, Pose2D(*job.start), Pose2D(*job.goal),
                                               opts)
    except MapPlanError as exc:
        return PairRow(**base, reached=False, status=exc.code.name, message=exc.message)
    return PairRow(**base, **record(result, cost, map_data))


__all__ = ["MEASURED", "ROW_CODEC", "PairJob", "PairRow", "job_key", "plan_pair", "prepared"]
