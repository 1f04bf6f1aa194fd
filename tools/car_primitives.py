"""Generate the road lattice's KS primitives and write them as a JSON file.

    python tools/car_primitives.py [--vehicle-type 2] [--dt 0.1] [--steps 10]
        [--speed-step 2.0] [--classes 26] [--lateral-cell 0.5]
        [--out config/primitives/car/ks_vehicle2_dt0.1.json]

Needs the ``commonroad`` extra (the published vehicle parameters come from
``commonroad-vehicle-models``). The file is what ``qlattice-plan commonroad`` loads for a
scenario of that dt; see :mod:`qlattice_planner.vehicle.primitives` for the moves.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from qlattice_planner.vehicle import (  # noqa: E402
    KSParameters,
    RoadLatticeSpec,
    VehicleType,
    generate_primitives,
    save_primitives,
)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--vehicle-type", type=int, default=2, choices=[t.value for t in VehicleType])
    ap.add_argument("--dt", type=float, default=0.1)
    ap.add_argument("--steps", type=int, default=10, help="time steps per primitive")
    ap.add_argument("--speed-step", type=float, default=2.0)
    ap.add_argument("--classes", type=int, default=26)
    ap.add_argument("--lateral-cell", type=float, default=0.5)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    try:
        spec = RoadLatticeSpec(args.dt, args.steps, args.speed_step, args.classes,
                               args.lateral_cell)
    except ValueError as exc:
        print(f"car_primitives: error: {exc}", file=sys.stderr)
        return 2
    out = args.out or Path("config/primitives/car") / \
        f"ks_vehicle{args.vehicle_type}_dt{args.dt:g}.json"
    t0 = time.perf_counter()
    prims = generate_primitives(spec, KSParameters.published(VehicleType(args.vehicle_type)))
    save_primitives(prims, out)
    moves = [len(m) for m in prims.by_class]
    print(f"{out}: {sum(moves)} primitives over {spec.num_classes} speed classes "
          f"(0..{spec.speed_mps(spec.num_classes - 1):g} m/s), at most {max(moves)} per class, "
          f"{spec.duration_s:g} s each, in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
