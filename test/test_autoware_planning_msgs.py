"""Autoware's ``autoware_planning_msgs/msg/Trajectory`` as this environment provides it.

In the PyPI-only virtual environment it is the bundled package
``interfaces/autoware_planning_msgs``, built by ``tools/build_interfaces.py`` during
``tools/dev.py setup``; with a sourced Autoware install it is the real one. Checked against
independent facts: Autoware's field lists (autowarefoundation/autoware_msgs 7025d8f, tag
1.12.0) pinned here and compared with a parser of the ``.msg`` text written here; Autoware's
RIHS01 hashes, computed from Autoware's own files at that commit with rosidl's type-description
generator in a scratch folder, pinned here; the descriptions regenerated from this repository's
files with rosidl alone; REP-2011's hash recomputed with this test suite's own code.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest
from helpers_interfaces import (
    check_regenerated,
    describe_in_clean_env,
    hash_of,
    installed_description,
    parse_msg,
    rihs01,
)
from test_autoware_msgs import build_interfaces

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_DIR = ROOT / "interfaces" / "autoware_planning_msgs"
BUNDLE = build_interfaces.AUTOWARE_PLANNING_MSGS
VENV = Path(sys.prefix)
#: Autoware's hashes (from its 1.12.0 files, see the module docstring).
AUTOWARE_HASHES = {
    "Trajectory": "RIHS01_8259168af0abd0d3fa8297048f83aae4dad0955bd2d4e0904bcdc4f6f99a61b2",
    "TrajectoryPoint": "RIHS01_7c702c786bee4e719bb38aa03d89ec917c55f7e89369351db51125052f6328c6",
}
#: Autoware's fields (type, name) of each definition, in order.
AUTOWARE_FIELDS = {
    "Trajectory": [("std_msgs/Header", "header"),
                   ("autoware_planning_msgs/TrajectoryPoint[]", "points")],
    "TrajectoryPoint": [("builtin_interfaces/Duration", "time_from_start"),
                        ("geometry_msgs/Pose", "pose"),
                        ("float32", "longitudinal_velocity_mps"),
                        ("float32", "lateral_velocity_mps"), ("float32", "acceleration_mps2"),
                        ("float32", "heading_rate_rps"), ("float32", "front_wheel_angle_rad"),
                        ("float32", "rear_wheel_angle_rad")],
}
DEPS = ["builtin_interfaces", "geometry_msgs", "std_msgs"]


@pytest.mark.parametrize("name", sorted(AUTOWARE_FIELDS))
def test_definition_has_autowares_fields(name):
    fields, constants = parse_msg((PACKAGE_DIR / "msg" / f"{name}.msg").read_text())
    assert fields == AUTOWARE_FIELDS[name] and constants == {}


def test_package_holds_the_two_definitions_and_its_attribution():
    assert sorted(p.stem for p in (PACKAGE_DIR / "msg").glob("*.msg")) == sorted(AUTOWARE_FIELDS)
    sources = (PACKAGE_DIR / "SOURCES.md").read_text()
    assert "7025d8f7df0ead43037d86f8a4ffda8b397d0293" in sources
    assert all(h in sources for h in AUTOWARE_HASHES.values())
    assert "Apache License" in (PACKAGE_DIR / "LICENSE").read_text()
    cmake = (PACKAGE_DIR / "CMakeLists.txt").read_text()
    assert all(f'"msg/{name}.msg"' in cmake for name in AUTOWARE_FIELDS)


def _installed(name: str) -> dict:
    try:
        return installed_description("autoware_planning_msgs", "msg", name)
    except (LookupError, FileNotFoundError) as exc:
        pytest.fail(f"autoware_planning_msgs is not installed ({exc}): run python3 tools/dev.py setup")


@pytest.mark.ros
@pytest.mark.parametrize("name", sorted(AUTOWARE_HASHES))
def test_installed_type_hash_is_autowares(name):
    description = _installed(name)
    type_name = f"autoware_planning_msgs/msg/{name}"
    assert hash_of(description, type_name) == AUTOWARE_HASHES[name]
    assert rihs01(description["type_description_msg"]) == AUTOWARE_HASHES[name]


@pytest.mark.ros
def test_type_hashes_derive_from_the_definitions(tmp_path):
    """Regenerate both type descriptions with rosidl alone (no CMake), recompute the hashes."""
    check_regenerated(PACKAGE_DIR, "autoware_planning_msgs", "msg", sorted(AUTOWARE_HASHES), DEPS,
                      tmp_path)


_DESCRIBE = """\
import json, autoware_planning_msgs.msg as m
print(json.dumps({"module": m.__file__, "types": {
    n: list(getattr(m, n).get_fields_and_field_types().items()) for n in %r}}))
"""
#: rosidl's Python spelling of the .msg types used.
_PY_TYPES = {"float32": "float", "std_msgs/Header": "std_msgs/Header",
             "builtin_interfaces/Duration": "builtin_interfaces/Duration",
             "geometry_msgs/Pose": "geometry_msgs/Pose",
             "autoware_planning_msgs/TrajectoryPoint[]": "sequence<autoware_planning_msgs/TrajectoryPoint>"}


@pytest.mark.ros
def test_messages_import_in_a_clean_environment(tmp_path):
    if build_interfaces.real_package(VENV, BUNDLE) is not None:
        pytest.skip("autoware_planning_msgs comes from an install")
    assert build_interfaces.is_up_to_date(VENV, BUNDLE), \
        "tools/dev.py setup did not build autoware_planning_msgs"
    found = describe_in_clean_env(_DESCRIBE % sorted(AUTOWARE_FIELDS), tmp_path,
                                  build_interfaces.installed_module(VENV, BUNDLE))
    for name, fields in AUTOWARE_FIELDS.items():
        assert found["types"][name] == [[n, _PY_TYPES[t]] for t, n in fields], name


# ------------------------------------------------------------------ the build (setup time)


def test_a_steps_cpu_counts_the_descendants_it_waited_for(tmp_path):
    """The CPU seconds of a step include a grandchild's (the compilers under make): here a
    process that starts one that spins for 0.3 s of its own CPU time."""
    spin = "import time\nwhile time.process_time() < 0.3:\n    pass\n"
    outer = f"import subprocess, sys; subprocess.run([sys.executable, '-S', '-c', {spin!r}])"
    with (tmp_path / "log").open("w") as log:
        rc, cpu_s = build_interfaces._run_timed([sys.executable, "-S", "-c", outer], {}, log, tmp_path)
    assert rc == 0 and cpu_s >= 0.3


def test_bundles_that_need_a_build_are_built_side_by_side(tmp_path, monkeypatch):
    """ensure_interfaces builds every package that needs it at once (a barrier both builds
    must reach together: one after the other it would break), each with make -j CPUs / builds;
    one failing build is raised after the other finished, which stays built."""
    import threading

    fake = tmp_path / "venv"
    (fake / "bin").mkdir(parents=True)
    (fake / "bin" / "python").symlink_to(sys.executable)
    monkeypatch.setattr(build_interfaces, "is_up_to_date",
                        lambda venv, b: b.name == "autoware_perception_msgs")
    monkeypatch.setattr(build_interfaces, "real_package", lambda venv, b: None)
    together = threading.Barrier(2, timeout=60)
    calls, finished = [], []

    def fake_build(venv, bundle, jobs=None):
        calls.append((bundle.name, jobs))
        together.wait()
        if bundle.name == "nav2_msgs" and fail:
            raise build_interfaces.InterfaceBuildError("build of the bundled nav2_msgs failed")
        finished.append(bundle.name)
        return build_interfaces.BuildTime((build_interfaces.StepTime(bundle.name, "build", 2.0, 1.5),))

    monkeypatch.setattr(build_interfaces, "build", fake_build)
    jobs = max(1, (os.cpu_count() or 1) // 2)
    fail = False
    done = build_interfaces.ensure_interfaces(fake)
    assert done == {"nav2_msgs": build_interfaces.Outcome.BUILT,
                    "autoware_perception_msgs": build_interfaces.Outcome.UP_TO_DATE,
                    "autoware_planning_msgs": build_interfaces.Outcome.BUILT}
    assert sorted(calls) == [("autoware_planning_msgs", jobs), ("nav2_msgs", jobs)]
    calls.clear(), finished.clear(), together.reset()
    fail = True
    with pytest.raises(build_interfaces.InterfaceBuildError, match="nav2_msgs failed"):
        build_interfaces.ensure_interfaces(fake)
    assert finished == ["autoware_planning_msgs"] and len(calls) == 2
