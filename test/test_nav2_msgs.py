"""Nav2 Jazzy's ``nav2_msgs/action/ComputePathToPose`` as this environment provides it.

In the PyPI-only virtual environment it is the bundled package ``interfaces/nav2_msgs``, built by
``tools/build_interfaces.py`` during ``tools/dev.py setup``; on a ROS 2 install with Nav2 it is the
real one. Checked against independent facts: the definition's sha256 (``../shared/data``), the
error codes the issue lists, a parser of the ``.action`` text written here, the RIHS01 prefix and
suffix that ``../shared/data/SOURCES.md`` gives for Nav2 Jazzy, REP-2011's hash recomputed here,
and a goal answered by an ActionServer in another process.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import random
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
from helpers_interfaces import (
    check_regenerated,
    describe_in_clean_env,
    hash_of,
    installed_description,
    parse_msg,
    rihs01,
    share_directory,
)

from qlattice_planner.demo import stop

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_DIR = ROOT / "interfaces" / "nav2_msgs"
ACTION_FILE = PACKAGE_DIR / "action" / "ComputePathToPose.action"
SHARED_ACTION = ROOT.parent / "shared" / "data" / "nav2" / "interfaces" / "ComputePathToPose.action"
SERVER = Path(__file__).resolve().parent / "helpers_action_server.py"

#: sha256 of Nav2 Jazzy's ComputePathToPose.action (../shared/data/SOURCES.md).
JAZZY_SHA256 = "2a1bdad4de1f0308c51f154d39a7c6aad1919bf9cfa848fe621557c7f8a33060"
#: Nav2 Jazzy's action type hash as ../shared/data/SOURCES.md abbreviates it.
JAZZY_HASH_PREFIX, JAZZY_HASH_SUFFIX = "RIHS01_b11d50c9", "dc6febe9"
#: The error codes of Nav2 Jazzy's planner server (the issue; ../shared/notes/ros2-nav2-facts.md).
JAZZY_ERROR_CODES = {"NONE": 0, "UNKNOWN": 200, "INVALID_PLANNER": 201, "TF_ERROR": 202,
                     "START_OUTSIDE_MAP": 203, "GOAL_OUTSIDE_MAP": 204, "START_OCCUPIED": 205,
                     "GOAL_OCCUPIED": 206, "TIMEOUT": 207, "NO_VALID_PATH": 208}
ACTION_TYPE = "nav2_msgs/action/ComputePathToPose"
#: The interface packages nav2_msgs' actions refer to.
NAV2_DEPS = ("action_msgs", "builtin_interfaces", "geometry_msgs", "nav_msgs", "service_msgs",
             "std_msgs", "unique_identifier_msgs")
#: rosidl's Python name of an .action primitive type where it differs from the .action spelling.
_PY_TYPE_NAMES = {"bool": "boolean", "byte": "octet", "char": "uint8"}


def _build_interfaces():
    spec = importlib.util.spec_from_file_location("build_interfaces", ROOT / "tools" / "build_interfaces.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


build_interfaces = _build_interfaces()
VENV = Path(sys.prefix)


# ------------------------------------------------------------------ the .action text, parsed here

@dataclass(frozen=True)
class ActionText:
    """An .action file as three sections of (type, name) fields plus the result's constants."""

    goal: tuple[tuple[str, str], ...]
    result: tuple[tuple[str, str], ...]
    feedback: tuple[tuple[str, str], ...]
    result_constants: dict


def parse_action(text: str) -> ActionText:
    """Split at ``---`` lines; drop ``#`` comments; ``TYPE NAME=VALUE`` is a constant."""
    sections: list[list[str]] = [[]]
    for raw in text.splitlines():
        if raw.strip() == "---":
            sections.append([])
        else:
            sections[-1].append(raw)
    assert len(sections) == 3, f"an action has 3 sections, found {len(sections)}"
    parsed = [parse_msg("\n".join(lines)) for lines in sections]
    fields = [tuple(found) for found, _ in parsed]
    constants = [consts for _, consts in parsed]
    assert not constants[0] and not constants[2], "only the result defines constants here"
    return ActionText(fields[0], fields[1], fields[2], constants[1])


@pytest.fixture(scope="module")
def jazzy() -> ActionText:
    return parse_action(ACTION_FILE.read_text(encoding="utf-8"))


def test_bundled_definition_is_nav2_jazzys_unchanged(jazzy):
    data = ACTION_FILE.read_bytes()
    assert hashlib.sha256(data).hexdigest() == JAZZY_SHA256
    if SHARED_ACTION.is_file():
        assert data == SHARED_ACTION.read_bytes()
    assert jazzy.result_constants == JAZZY_ERROR_CODES
    assert [name for _, name in jazzy.goal] == ["goal", "start", "planner_id", "use_start"]
    assert [name for _, name in jazzy.result] == ["path", "planning_time", "error_code", "error_msg"]
    assert jazzy.feedback == ()
    attribution = (PACKAGE_DIR / "SOURCES.md").read_text()
    assert "f4108e5b1c2bce804a1aa0c7be6673a8eb4a1501" in attribution and JAZZY_SHA256 in attribution
    assert "Apache License" in (PACKAGE_DIR / "LICENSE").read_text()


# ------------------------------------------------------------------ the generated Python package

_DESCRIBE = """\
import json, nav2_msgs
from nav2_msgs.action import ComputePathToPose as A
print(json.dumps({
    "module": nav2_msgs.__file__,
    "goal": list(A.Goal.get_fields_and_field_types().items()),
    "result": list(A.Result.get_fields_and_field_types().items()),
    "feedback": list(A.Feedback.get_fields_and_field_types().items()),
    "constants": dict(type(A.Result).__prepare__("Result", ())),
}))
"""


def _real_nav2_msgs() -> Path | None:
    return build_interfaces.real_nav2_msgs(VENV)


def _expected_fields(fields: tuple[tuple[str, str], ...]) -> list[list[str]]:
    return [[name, _PY_TYPE_NAMES.get(kind, kind)] for kind, name in fields]


@pytest.mark.ros
def test_action_imports_in_a_clean_environment(jazzy, tmp_path):
    real = _real_nav2_msgs()
    if real is not None:
        pytest.skip(f"nav2_msgs comes from a ROS 2 install ({real}), not built into this venv")
    assert build_interfaces.is_up_to_date(VENV), "tools/dev.py setup did not build nav2_msgs"
    found = describe_in_clean_env(_DESCRIBE, tmp_path, build_interfaces.installed_module(VENV))
    assert found["goal"] == _expected_fields(jazzy.goal)
    assert found["result"] == _expected_fields(jazzy.result)
    assert found["feedback"] == _expected_fields(jazzy.feedback) == []
    assert found["constants"] == jazzy.result_constants == JAZZY_ERROR_CODES


def test_failed_build_leaves_no_stamp_and_one_line(tmp_path, monkeypatch, capsys):
    """A build that cannot start (here: CC names no program) removes the stamp and says why."""
    fake = tmp_path / "venv"
    (fake / "bin").mkdir(parents=True)
    (fake / "bin" / "python").symlink_to(sys.executable)
    (fake / build_interfaces.STAMP_NAME).write_text(build_interfaces.source_digest())
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    monkeypatch.setattr(build_interfaces, "real_nav2_msgs", lambda venv: None)
    assert build_interfaces.main(["--venv", str(fake), "--force"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no C compiler found" in err and "no-such-cc" in err, err
    assert not (fake / build_interfaces.STAMP_NAME).exists()
    assert not build_interfaces.is_up_to_date(fake)


def test_a_nav2_msgs_outside_the_venv_is_used_instead_of_building(tmp_path, monkeypatch):
    """A nav2_msgs with ComputePathToPose on PYTHONPATH (as a sourced Nav2 install puts it) wins."""
    if _real_nav2_msgs() is not None:
        pytest.skip("a real nav2_msgs is already on the path")
    action = tmp_path / "overlay" / "nav2_msgs" / "action"
    action.mkdir(parents=True)
    (action.parent / "__init__.py").write_text("")
    (action / "__init__.py").write_text("ComputePathToPose = ComputePathThroughPoses = object()\n")
    for kind, names in build_interfaces.NAV2_MSGS.also:  # a real Nav2 has the costmap types too
        (action.parent / kind).mkdir()
        (action.parent / kind / "__init__.py").write_text(" = ".join(names) + " = object()\n")
    stamp = VENV / build_interfaces.STAMP_NAME
    before = stamp.read_text() if stamp.is_file() else None
    monkeypatch.setenv("PYTHONPATH", str(tmp_path / "overlay"))
    assert build_interfaces.real_nav2_msgs(VENV) == (action.parent / "__init__.py").resolve()
    assert build_interfaces.ensure_bundle(VENV, build_interfaces.NAV2_MSGS, force=True) \
        is build_interfaces.Outcome.REAL_PACKAGE
    assert (stamp.read_text() if stamp.is_file() else None) == before, "nothing was built or unstamped"
    (action / "__init__.py").write_text("")  # a nav2_msgs without the action does not count
    assert build_interfaces.real_nav2_msgs(VENV) is None


# ------------------------------------------------------------------ type hashes

def _installed_description() -> tuple[Path, dict]:
    return share_directory("nav2_msgs"), installed_description("nav2_msgs", "action",
                                                               "ComputePathToPose")


def test_type_hash_is_nav2_jazzys():
    share, description = _installed_description()
    assert hashlib.sha256((share / "action" / "ComputePathToPose.action").read_bytes()).hexdigest() \
        == JAZZY_SHA256
    msg = description["type_description_msg"]
    assert msg["type_description"]["type_name"] == ACTION_TYPE
    full = rihs01(msg)
    assert full == hash_of(description, ACTION_TYPE)
    assert full.startswith(JAZZY_HASH_PREFIX) and full.endswith(JAZZY_HASH_SUFFIX), full
    assert len(full) == len("RIHS01_") + 64


@pytest.mark.ros
def test_type_hash_derives_from_the_bundled_definition(tmp_path):
    """Regenerate the type description from interfaces/nav2_msgs with rosidl alone (no CMake)."""
    check_regenerated(PACKAGE_DIR, "nav2_msgs", "action", ["ComputePathToPose"], NAV2_DEPS, tmp_path)


# ------------------------------------------------------------------ an action across two processes

def _wait(predicate, timeout_s: float, step_s: float = 0.05) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(step_s)
    return predicate()


@pytest.mark.ros
def test_goal_and_result_between_two_processes(tmp_path):
    pytest.importorskip("rclpy")
    import rclpy
    from action_msgs.msg import GoalStatus
    from nav2_msgs.action import ComputePathToPose
    from rclpy.action import ActionClient
    from rclpy.executors import SingleThreadedExecutor

    from qlattice_planner.ros.client import ros_environment

    rng = random.SystemRandom()
    env = ros_environment(domain_id=rng.randint(1, 100))
    action_name = f"/qlt_nav2_{os.getpid()}_{rng.randint(0, 1 << 30)}/compute_path_to_pose"
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    log = tmp_path / "server.log"
    with open(log, "w") as fh:
        server = subprocess.Popen([sys.executable, str(SERVER), action_name], env=env, stdout=fh,
                                  stderr=subprocess.STDOUT, cwd=tmp_path)
    context = rclpy.Context()
    node = client = None
    try:
        assert _wait(lambda: "ready" in log.read_text() or server.poll() is not None, 60), log.read_text()
        assert server.poll() is None, log.read_text()
        rclpy.init(args=[], context=context)
        node = rclpy.create_node("nav2_msgs_test_client", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        client = ActionClient(node, ComputePathToPose, action_name)
        assert client.wait_for_server(timeout_sec=30), "action server not discovered"

        def call(goal):
            sent = client.send_goal_async(goal)
            executor.spin_until_future_complete(sent, timeout_sec=10)
            handle = sent.result()
            assert handle is not None and handle.accepted
            done = handle.get_result_async()
            executor.spin_until_future_complete(done, timeout_sec=10)
            assert done.result() is not None, "no result"
            return done.result()

        goal = ComputePathToPose.Goal()
        goal.goal.header.frame_id = "map"
        goal.goal.pose.position.x, goal.goal.pose.position.y = 2.0, 1.0
        goal.start.header.frame_id = "map"
        goal.start.pose.position.x, goal.start.pose.position.y = 0.5, -0.5
        goal.use_start = True
        goal.planner_id = "straight"
        answer = call(goal)
        assert answer.status == GoalStatus.STATUS_SUCCEEDED
        result = answer.result
        assert result.error_code == ComputePathToPose.Result.NONE == 0
        assert result.path.header.frame_id == "map"
        assert len(result.path.poses) == 11
        assert all(p.header.frame_id == "map" for p in result.path.poses)
        first, last = result.path.poses[0].pose.position, result.path.poses[-1].pose.position
        assert (first.x, first.y) == (0.5, -0.5) and (last.x, last.y) == (2.0, 1.0)
        assert result.planning_time.sec == 0 and result.planning_time.nanosec == 1_000_000

        goal.planner_id = "no-such-planner"
        answer = call(goal)
        assert answer.status == GoalStatus.STATUS_ABORTED
        assert answer.result.error_code == ComputePathToPose.Result.INVALID_PLANNER == 201
        assert "no-such-planner" in answer.result.error_msg and not answer.result.path.poses

        # the server's feedback topic carries the type hash of the generated description
        feedback_topic = f"{action_name}/_action/feedback"
        assert _wait(lambda: node.get_publishers_info_by_topic(feedback_topic), 10)
        _, description = _installed_description()
        expected = hash_of(description, f"{ACTION_TYPE}_FeedbackMessage")
        assert [str(i.topic_type_hash) for i in node.get_publishers_info_by_topic(feedback_topic)] \
            == [expected]
    finally:
        if client is not None:
            client.destroy()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
        stop(server, timeout_s=15.0)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    assert server.returncode == 0, log.read_text()


# ------------------------------------------------------------------ colcon on a real install

def _colcon() -> list[str] | None:
    if importlib.util.find_spec("colcon_core") is not None:
        return [sys.executable, "-m", "colcon"]
    found = shutil.which("colcon")
    return [found] if found else None


@pytest.mark.ros
def test_colcon_workspace_sees_only_the_planner(tmp_path):
    """colcon stops at the repository root's package.xml: the bundled nav2_msgs stays invisible."""
    colcon = _colcon()
    if colcon is None:
        pytest.skip("colcon is not installed (pip install colcon-common-extensions colcon-ros)")
    src = tmp_path / "ws" / "src"
    shutil.copytree(ROOT, src / "qlattice_planner", ignore=shutil.ignore_patterns(
        ".venv", ".git", "build", "install", "log", "out", "__pycache__", "*.egg-info",
        ".hypothesis", ".pytest_cache"))
    env = {k: v for k, v in os.environ.items() if k not in ("COLCON_DEFAULTS_FILE", "PYTHONPATH")}
    env["COLCON_HOME"] = str(tmp_path / "colcon_home")

    def names(base: Path) -> list[str]:
        proc = subprocess.run(colcon + ["list", "--names-only", "--base-paths", str(base)],
                              cwd=tmp_path / "ws", env=env, capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr
        return proc.stdout.split()

    assert names(src) == ["qlattice_planner"]
    # the crawler does find the package where it is pointed at it: the check above is not vacuous
    assert names(src / "qlattice_planner" / "interfaces") == ["autoware_perception_msgs",
                                                              "autoware_planning_msgs", "nav2_msgs"]


# ------------------------------------------------------------------ ComputePathThroughPoses

THROUGH_FILE = PACKAGE_DIR / "action" / "ComputePathThroughPoses.action"
SHARED_THROUGH = SHARED_ACTION.parent / "ComputePathThroughPoses.action"
#: sha256 of Nav2 Jazzy's ComputePathThroughPoses.action (../shared/data/SOURCES.md).
THROUGH_SHA256 = "f314ad51607adde73808d1578076128579ffdc3a4d6174d9e632f130326ad426"
#: Its error codes (Nav2 Jazzy: ComputePathToPose's + 100, and NO_VIAPOINTS_GIVEN).
THROUGH_ERROR_CODES = {"NONE": 0, "UNKNOWN": 300, "INVALID_PLANNER": 301, "TF_ERROR": 302,
                       "START_OUTSIDE_MAP": 303, "GOAL_OUTSIDE_MAP": 304, "START_OCCUPIED": 305,
                       "GOAL_OCCUPIED": 306, "TIMEOUT": 307, "NO_VALID_PATH": 308,
                       "NO_VIAPOINTS_GIVEN": 309}


def test_through_poses_definition_is_nav2_jazzys_unchanged():
    data = THROUGH_FILE.read_bytes()
    assert hashlib.sha256(data).hexdigest() == THROUGH_SHA256
    if SHARED_THROUGH.is_file():
        assert data == SHARED_THROUGH.read_bytes()
    parsed = parse_action(data.decode())
    assert parsed.result_constants == THROUGH_ERROR_CODES
    assert [name for _, name in parsed.goal] == ["goals", "start", "planner_id", "use_start"]
    assert THROUGH_SHA256 in (PACKAGE_DIR / "SOURCES.md").read_text()


@pytest.mark.ros
def test_through_poses_codes_of_the_node_are_nav2_s():
    """The node's ErrorCode -> ComputePathThroughPoses code, checked against the
    definition's constants by name."""
    pytest.importorskip("rclpy")
    from qlattice_planner.results import ErrorCode
    from qlattice_planner.ros.actions import through_poses_code
    for code in ErrorCode:
        nav2 = code.value if code.value in THROUGH_ERROR_CODES else None
        if nav2 is not None:
            assert through_poses_code(code) == THROUGH_ERROR_CODES[nav2], code


def test_through_poses_type_hash_is_recomputed_from_its_description():
    share = share_directory("nav2_msgs")
    description = json.loads((share / "action" / "ComputePathThroughPoses.json").read_text())
    assert hashlib.sha256((share / "action" / "ComputePathThroughPoses.action").read_bytes()) \
        .hexdigest() == THROUGH_SHA256
    msg = description["type_description_msg"]
    name = "nav2_msgs/action/ComputePathThroughPoses"
    assert msg["type_description"]["type_name"] == name
    assert rihs01(msg) == hash_of(description, name)


@pytest.mark.ros
def test_through_poses_type_hash_derives_from_the_bundled_definition(tmp_path):
    check_regenerated(PACKAGE_DIR, "nav2_msgs", "action", ["ComputePathThroughPoses"], NAV2_DEPS,
                      tmp_path)
