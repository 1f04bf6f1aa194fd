"""Autoware's ``autoware_perception_msgs/msg/PredictedObjects`` as this environment provides it.

In the PyPI-only virtual environment it is the bundled package
``interfaces/autoware_perception_msgs``, built by ``tools/build_interfaces.py`` during
``tools/dev.py setup``; with a sourced Autoware install it is the real one. Checked against
independent facts: the sha256 of Autoware's definitions (SOURCES.md), the fields as a parser of
the ``.msg`` text written here reads them, the type descriptions regenerated from the files with
rosidl alone, and REP-2011's hash recomputed here.
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
from pathlib import Path

import pytest
from helpers_interfaces import check_regenerated, describe_in_clean_env, parse_msg

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_DIR = ROOT / "interfaces" / "autoware_perception_msgs"
#: sha256 of Autoware's definitions at autowarefoundation/autoware_msgs 7025d8f (tag 1.12.0).
AUTOWARE_SHA256 = {
    "ObjectClassification": "f9f287e112c168ca26ac0626d60e005bd4547426a7c6c7effe5c5c088e4768bd",
    "PredictedObject": "587b67a03f9f382b1b3800c9ac4fc88c5e4ab85d83a3de71974ba98d633fbaa3",
    "PredictedObjectKinematics": "63b546f3edcd71b6fa0ba5edacffb62a3f5fbdaeefed75105742d706a03e691e",
    "PredictedObjects": "5d778c1361ae41193e3bf0bcbececcf676f09d88f8a0edc36af98a1991ddba35",
    "PredictedPath": "7d6ee81b9f961e0d7e9f9c4a7766ffbe2aa6308dd7d0731d65953a7d1e859ef1",
    "Shape": "869b273ebc158b0ffab71ea4a923dd520de1f89d5e9ef3bbeed5bfd279dbeed0",
}
_PY_TYPE_NAMES = {"float32": "float", "float64": "double"}


def _build_interfaces():
    spec = importlib.util.spec_from_file_location("build_interfaces", ROOT / "tools" / "build_interfaces.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


build_interfaces = _build_interfaces()
BUNDLE = build_interfaces.AUTOWARE_PERCEPTION_MSGS
VENV = Path(sys.prefix)


def test_bundled_definitions_are_autowares_unchanged():
    for name, digest in AUTOWARE_SHA256.items():
        data = (PACKAGE_DIR / "msg" / f"{name}.msg").read_bytes()
        assert hashlib.sha256(data).hexdigest() == digest, name
    assert sorted(p.stem for p in (PACKAGE_DIR / "msg").glob("*.msg")) == sorted(AUTOWARE_SHA256)
    attribution = (PACKAGE_DIR / "SOURCES.md").read_text()
    assert "7025d8f7df0ead43037d86f8a4ffda8b397d0293" in attribution
    assert all(d in attribution for d in AUTOWARE_SHA256.values())
    assert "Apache License" in (PACKAGE_DIR / "LICENSE").read_text()
    cmake = (PACKAGE_DIR / "CMakeLists.txt").read_text()
    assert "ament_cmake_auto" not in cmake.split("\n", 4)[-1]  # written plainly
    assert all(f'"msg/{name}.msg"' in cmake for name in AUTOWARE_SHA256)


def _real() -> Path | None:
    return build_interfaces.real_package(VENV, BUNDLE)


_DESCRIBE = """\
import json, autoware_perception_msgs.msg as m
print(json.dumps({"module": m.__file__, "types": {
    n: list(getattr(m, n).get_fields_and_field_types().items()) for n in %r},
    "shape": [m.Shape.BOUNDING_BOX, m.Shape.CYLINDER, m.Shape.POLYGON]}))
"""


@pytest.mark.ros
def test_messages_import_in_a_clean_environment(tmp_path):
    if _real() is not None:
        pytest.skip(f"autoware_perception_msgs comes from an install ({_real()})")
    assert build_interfaces.is_up_to_date(VENV, BUNDLE), \
        "tools/dev.py setup did not build autoware_perception_msgs"
    found = describe_in_clean_env(_DESCRIBE % sorted(AUTOWARE_SHA256), tmp_path,
                                  build_interfaces.installed_module(VENV, BUNDLE))
    for name in AUTOWARE_SHA256:
        fields, constants = parse_msg((PACKAGE_DIR / "msg" / f"{name}.msg").read_text())
        assert [f[0] for f in found["types"][name]] == [n for _, n in fields], name
        for (kind, _), (_, py) in zip(fields, found["types"][name]):
            base = kind.removesuffix("[]").split("/")[-1]
            assert py.split("/")[-1].removeprefix("sequence<").rstrip(">") \
                == _PY_TYPE_NAMES.get(base, base), (name, kind, py)
    _, shape = parse_msg((PACKAGE_DIR / "msg" / "Shape.msg").read_text())
    assert found["shape"] == [shape["BOUNDING_BOX"], shape["CYLINDER"], shape["POLYGON"]] == [0, 1, 2]


@pytest.mark.ros
def test_type_hashes_derive_from_the_definitions(tmp_path):
    """Regenerate every type description with rosidl alone (no CMake), recompute the hashes."""
    check_regenerated(PACKAGE_DIR, "autoware_perception_msgs", "msg", sorted(AUTOWARE_SHA256),
                      ["builtin_interfaces", "geometry_msgs", "std_msgs", "unique_identifier_msgs"],
                      tmp_path)
    from autoware_perception_msgs.msg import PredictedObjects
    assert PredictedObjects.__module__.startswith("autoware_perception_msgs.msg")
