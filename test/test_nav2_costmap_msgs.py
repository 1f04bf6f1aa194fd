"""The bundled nav2_msgs costmap messages and services carry Nav2 Jazzy's type hashes.

The expected RIHS01 hashes were computed from the real Jazzy definitions (navigation2 tag
1.3.13, commit f4108e5b1c2bce804a1aa0c7be6673a8eb4a1501, ``nav2_msgs/msg`` and ``nav2_msgs/srv``)
in a scratch build with rosidl's own type-description generator, and are pinned here; the test
checks the installed build's descriptions against them and recomputes each hash from its
description (REP-2011) with the hasher of test_nav2_msgs.py, and regenerates the descriptions
from this repository's definitions with rosidl alone.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from test_nav2_msgs import PACKAGE_DIR, rihs01, share_directory

#: Nav2 Jazzy's hashes (from its 1.3.13 files, see the module docstring).
JAZZY_HASHES = {
    "msg/Costmap": "RIHS01_d51bf7aecafdbb3f8f98215de648abe6d53f8db69156d6e143125d2ad2bf0027",
    "msg/CostmapMetaData":
        "RIHS01_1a41ec8428d50c3b4cd3f9055e1adb0eaec72fb39ae11686b59218f6e0884cbd",
    "srv/GetCostmap": "RIHS01_1c3d7c36488ea60fb6ddf76482faf36cee004e29433fea60b8cee011fcd8ad73",
    "srv/ClearEntireCostmap":
        "RIHS01_553f54f9cadab44553fdf5627433fcb6701f71c1fc2eb55a7b4a004fdeeab952",
    "srv/ClearCostmapExceptRegion":
        "RIHS01_66032323269ef923ab356273a7b7fc1c5acd9ccd46cd14bdcd265642a4012b05",
    "srv/ClearCostmapAroundRobot":
        "RIHS01_24973b6e8b3e7ec70c37d6b411f1e32cef44051dfe7f34ad0ee7d6d9055cd6ea",
    "srv/IsPathValid": "RIHS01_0949cf401a29b88bd6e2a8cd8c1df0ccd9374ca4e51557266eaab2b0a9db5778",
}
#: Jazzy's fields (name, type) of each definition, in order.
JAZZY_FIELDS = {
    "msg/Costmap": [("header", "std_msgs/Header"), ("metadata", "CostmapMetaData"),
                    ("data", "uint8[]")],
    "msg/CostmapMetaData": [("map_load_time", "builtin_interfaces/Time"),
                            ("update_time", "builtin_interfaces/Time"), ("layer", "string"),
                            ("resolution", "float32"), ("size_x", "uint32"),
                            ("size_y", "uint32"), ("origin", "geometry_msgs/Pose")],
    "srv/GetCostmap": [("specs", "nav2_msgs/CostmapMetaData"), ("map", "nav2_msgs/Costmap")],
    "srv/ClearEntireCostmap": [("request", "std_msgs/Empty"), ("response", "std_msgs/Empty")],
    "srv/ClearCostmapExceptRegion": [("reset_distance", "float32"),
                                     ("response", "std_msgs/Empty")],
    "srv/ClearCostmapAroundRobot": [("reset_distance", "float32"),
                                    ("response", "std_msgs/Empty")],
    "srv/IsPathValid": [("path", "nav_msgs/Path"), ("is_valid", "bool"),
                        ("invalid_pose_indices", "int32[]")],
}


def _fields(text: str) -> list[tuple[str, str]]:
    """(name, type) of every field of a .msg/.srv text (comments and ``---`` dropped)."""
    out = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if line and line != "---":
            kind, name = line.split()[:2]
            out.append((name, kind))
    return out


@pytest.mark.parametrize("name", sorted(JAZZY_HASHES))
def test_definition_has_jazzys_fields(name):
    text = (PACKAGE_DIR / f"{name}.{name.split('/')[0]}").read_text()
    assert _fields(text) == JAZZY_FIELDS[name]


@pytest.mark.parametrize("name", sorted(JAZZY_HASHES))
def test_installed_type_hash_is_jazzys(name):
    try:
        share = share_directory("nav2_msgs")
    except LookupError as exc:
        pytest.skip(str(exc))
    path = share / f"{name}.json"
    if not path.is_file():
        pytest.fail(f"{path} missing: the installed nav2_msgs predates the costmap interfaces "
                    "(run python3 tools/dev.py setup)")
    description = json.loads(path.read_text())
    type_name = f"nav2_msgs/{name}"
    found = {h["type_name"]: h["hash_string"] for h in description["type_hashes"]}
    assert found[type_name] == JAZZY_HASHES[name]
    assert rihs01(description["type_description_msg"]) == JAZZY_HASHES[name]


@pytest.mark.ros
def test_hashes_derive_from_the_bundled_definitions(tmp_path):
    """Regenerate every description from interfaces/nav2_msgs with rosidl alone (no CMake)."""
    msg_adapter = pytest.importorskip("rosidl_adapter.msg")
    srv_adapter = pytest.importorskip("rosidl_adapter.srv")
    generator = pytest.importorskip("rosidl_generator_type_description")
    idl = tmp_path / "idl"
    tuples = []
    for name in sorted(JAZZY_HASHES):
        kind, stem = name.split("/")
        (idl / kind).mkdir(parents=True, exist_ok=True)
        convert = msg_adapter.convert_msg_to_idl if kind == "msg" else \
            srv_adapter.convert_srv_to_idl
        convert(PACKAGE_DIR, "nav2_msgs", Path(kind) / f"{stem}.{kind}", idl / kind)
        tuples.append(f"{idl}:{kind}/{stem}.idl")
    deps = ["builtin_interfaces", "geometry_msgs", "nav_msgs", "service_msgs", "std_msgs"]
    arguments = {"package_name": "nav2_msgs", "output_dir": str(tmp_path / "out"),
                 "idl_tuples": tuples,
                 "include_paths": [f"{d}:{share_directory(d)}" for d in deps]
                 + [f"nav2_msgs:{idl}"]}
    (tmp_path / "args.json").write_text(json.dumps(arguments))
    generator.generate_type_hash(str(tmp_path / "args.json"))
    for name, expected in JAZZY_HASHES.items():
        description = json.loads((tmp_path / "out" / f"{name}.json").read_text())
        assert description["type_hashes"][0]["hash_string"] == expected, name
