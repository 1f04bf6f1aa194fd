"""Path geometry in metres: the primitives' own poses, placed in the map frame.

A lattice configuration sits at its cell centre; a primitive's poses (cells
relative to its start cell's centre, yaw in radians: the arcs of a Nav2 lattice
file, a straight segment for YAML primitives, poses at one position for an
in-place rotation) become ``centre + pose * lattice_resolution``. The path
starts with the request's start pose (when given), then the start
configuration, then every pose of every primitive; its last pose is the
configuration reached. Consecutive duplicates are dropped. Yaw is the
primitive's own (for straight YAML moves the direction of travel).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..lattice import Configuration, MotionPrimitive, PrimitiveSet, Trajectory

PathPose = tuple[float, float, float]
#: In the timing of a step's poses a quarter turn weighs as much as one cell of travel.
QUARTER_TURN_RAD = math.pi / 2


def _start_yaw(primitives: PrimitiveSet, conf: Configuration,
               first: MotionPrimitive | None) -> float:
    if primitives.has_headings:
        return primitives.class_headings_rad[conf.c]
    if first is not None and (first.dx or first.dy):
        return math.atan2(first.dy, first.dx)
    return 0.0


def _same(a: PathPose, b: PathPose) -> bool:
    return (abs(a[0] - b[0]) < 1e-9 and abs(a[1] - b[1]) < 1e-9
            and abs(math.remainder(a[2] - b[2], 2 * math.pi)) < 1e-9)


def path_poses(steps: Sequence[tuple[Configuration, MotionPrimitive]], start: Configuration,
               primitives: PrimitiveSet, resolution_m: float,
               origin_xy_m: tuple[float, float],
               start_pose: tuple[float, float, float | None] | None = None) -> list[PathPose]:
    """Poses [x, y, yaw] in metres of a sequence of (configuration before, primitive) steps.

    Parameters
    ----------
    steps : sequence of (Configuration, MotionPrimitive)
        Each non-null primitive with the configuration it starts from.
    start : Configuration
        The start configuration (the first step's, or the only one).
    resolution_m, origin_xy_m : the lattice's cell size and the outer corner of cell (0, 0)
    start_pose : (x, y, yaw or None), optional
        The request's start pose; it becomes the first pose (yaw None: the
        start configuration's).
    """
    ox, oy = origin_xy_m

    def centre(c: Configuration) -> tuple[float, float]:
        return ox + (c.x + 0.5) * resolution_m, oy + (c.y + 0.5) * resolution_m

    first = steps[0][1] if steps else None
    yaw0 = _start_yaw(primitives, start, first)
    out: list[PathPose] = []
    if start_pose is not None:
        out.append((float(start_pose[0]), float(start_pose[1]),
                    yaw0 if start_pose[2] is None else float(start_pose[2])))
    cx, cy = centre(start)
    out.append((cx, cy, yaw0))
    for conf, prim in steps:
        bx, by = centre(conf)
        poses = prim.poses
        if not poses:  # a primitive without geometry: its end, with the chord yaw
            yaw = math.atan2(prim.dy, prim.dx) if (prim.dx or prim.dy) else out[-1][2]
            poses = ((float(prim.dx), float(prim.dy), yaw),)
        for px, py, yaw in poses:
            if not primitives.has_headings and (prim.dx or prim.dy):
                yaw = math.atan2(prim.dy, prim.dx)
            out.append((bx + px * resolution_m, by + py * resolution_m, float(yaw)))
    deduped = [out[0]]
    for pose in out[1:]:
        if not _same(pose, deduped[-1]):
            deduped.append(pose)
    return deduped


def trajectory_poses(trajectory: Trajectory, primitives: PrimitiveSet, resolution_m: float,
                     origin_xy_m: tuple[float, float] = (0.0, 0.0),
                     start_pose: tuple[float, float, float | None] | None = None
                     ) -> list[PathPose]:
    """:func:`path_poses` of one decoded trajectory (e.g. a node plan) in a grid's frame."""
    steps = list(zip(trajectory.configurations[:-1], trajectory.primitives))
    return path_poses(steps, trajectory.configurations[0], primitives, resolution_m,
                      origin_xy_m, start_pose)


def path_length_m(poses: Sequence[PathPose]) -> float:
    """Length of the polyline through the poses (translation only)."""
    return float(sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(poses, poses[1:])))


def timed_path_poses(steps: Sequence[tuple[Configuration, MotionPrimitive]], start: Configuration,
                     primitives: PrimitiveSet, resolution_m: float,
                     origin_xy_m: tuple[float, float], step_duration_s: float,
                     start_pose: tuple[float, float, float | None] | None = None
                     ) -> tuple[list[PathPose], list[float]]:
    """:func:`path_poses` with the planned time of every pose (seconds from the plan start).

    ``steps`` holds every step, waits (null primitives) included: step k lasts from
    k x ``step_duration_s`` to (k + 1) x ``step_duration_s``; the path's first pose is at
    0, a primitive's poses are spread over its step by the way along them (the distance,
    plus one cell per quarter turn: :data:`QUARTER_TURN_RAD`), and a wait repeats the pose
    it waits at with the step's end time. A start pose off its cell's centre is at 0 and the centre belongs to
    the first step (the way to it is travelled then; the cell is the same). So a pose
    repeats only for a wait and the times increase strictly, but for a plan of no step
    (the start pose, then its cell's centre, both at 0). Poses at the same place and
    time are merged.
    """
    ox, oy = origin_xy_m
    moving = [s for s in steps if not s[1].is_null]
    first = moving[0][1] if moving else None
    yaw0 = _start_yaw(primitives, start, first)
    out: list[PathPose] = []
    times: list[float] = []
    centre = (ox + (start.x + 0.5) * resolution_m, oy + (start.y + 0.5) * resolution_m, yaw0)
    if start_pose is not None:
        out.append((float(start_pose[0]), float(start_pose[1]),
                    yaw0 if start_pose[2] is None else float(start_pose[2])))
        times.append(0.0)
    lead = [centre] if out and steps and not _same(out[0], centre) else []
    if not lead:
        out.append(centre)
        times.append(0.0)
    for k, (conf, prim) in enumerate(steps):
        t0, t1 = k * step_duration_s, (k + 1) * step_duration_s
        if prim.is_null:
            part = lead or [out[-1]]
        else:
            part = lead + path_poses([(conf, prim)], conf, primitives, resolution_m,
                                     origin_xy_m)[1:]
        lead = []
        prev = out[-1]
        lengths = []
        for pose in part:   # how far each pose is from the one before: travel and turning
            turn = abs(math.remainder(pose[2] - prev[2], 2 * math.pi))
            lengths.append(math.hypot(pose[0] - prev[0], pose[1] - prev[1])
                           + turn * resolution_m / QUARTER_TURN_RAD)
            prev = pose
        total = sum(lengths)
        done = 0.0
        for i, (pose, length) in enumerate(zip(part, lengths)):
            done += length
            frac = done / total if total > 1e-12 else (i + 1) / len(part)
            out.append(pose)
            times.append(t0 + frac * (t1 - t0))
    merged_poses, merged_times = [out[0]], [times[0]]
    for pose, t in zip(out[1:], times[1:]):
        if _same(pose, merged_poses[-1]) and abs(t - merged_times[-1]) < 1e-12:
            continue
        merged_poses.append(pose)
        merged_times.append(t)
    return merged_poses, merged_times
