"""The interface-hash check and the .msg/.action text parser that test_nav2_msgs.py and
test_autoware_msgs.py share.

An installed interface package carries, per type, a JSON type description and its REP-2011
hash. Checked against independent facts: the hash recomputed here from the description
(:func:`rihs01`, written from REP-2011, not rosidl's code), and the descriptions regenerated
from the bundled definition files with rosidl alone, no CMake (:func:`check_regenerated`).
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import pytest


def rihs01(type_description_msg: dict) -> str:
    """REP-2011 RIHS01 hash: sha256 of the type description's compact JSON, defaults removed."""
    def hashable(td: dict) -> dict:
        return {"type_name": td["type_name"],
                "fields": [{k: v for k, v in f.items() if k != "default_value"} for f in td["fields"]]}
    content = {"type_description": hashable(type_description_msg["type_description"]),
               "referenced_type_descriptions": [
                   hashable(td) for td in type_description_msg["referenced_type_descriptions"]]}
    text = json.dumps(content, ensure_ascii=True, separators=(", ", ": "))
    return "RIHS01_" + hashlib.sha256(text.encode("utf-8")).hexdigest()


def share_directory(package: str) -> Path:
    """``share/<package>`` of the first prefix (AMENT_PREFIX_PATH, then this venv) indexing it.

    A sourced ROS install sets AMENT_PREFIX_PATH; the PyPI venv is a prefix of its own without it.
    """
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    for prefix in map(Path, prefixes + [sys.prefix]):
        if (prefix / "share" / "ament_index" / "resource_index" / "packages" / package).is_file():
            return prefix / "share" / package
    raise LookupError(f"{package} is in no ament prefix ({prefixes + [sys.prefix]})")


def hash_of(description: dict, type_name: str) -> str:
    """The hash an installed description file records for ``type_name``."""
    return next(h["hash_string"] for h in description["type_hashes"] if h["type_name"] == type_name)


def installed_description(package: str, kind: str, name: str) -> dict:
    """The installed ``share/<package>/<kind>/<name>.json`` (kind: ``msg`` or ``action``)."""
    return json.loads((share_directory(package) / kind / f"{name}.json").read_text())


def check_regenerated(package_dir: Path, package: str, kind: str, names: Sequence[str],
                      deps: Sequence[str], tmp_path: Path) -> None:
    """Regenerate the type descriptions of ``names`` (``kind``: ``msg`` or ``action``) from
    ``package_dir`` with rosidl alone and assert each equals the installed one and its
    recomputed hash the installed hash (skipped without the rosidl Python packages)."""
    adapter = pytest.importorskip(f"rosidl_adapter.{kind}")
    generator = pytest.importorskip("rosidl_generator_type_description")
    idl_dir = tmp_path / "idl" / kind
    idl_dir.mkdir(parents=True)
    convert = adapter.convert_msg_to_idl if kind == "msg" else adapter.convert_action_to_idl
    for name in names:
        convert(package_dir, package, Path(f"{kind}/{name}.{kind}"), idl_dir)
    arguments = {
        "package_name": package,
        "output_dir": str(tmp_path / "out"),
        "idl_tuples": [f"{tmp_path / 'idl'}:{kind}/{name}.idl" for name in sorted(names)],
        "include_paths": [f"{d}:{share_directory(d)}" for d in deps],
    }
    (tmp_path / "args.json").write_text(json.dumps(arguments))
    generator.generate_type_hash(str(tmp_path / "args.json"))
    for name in names:
        regenerated = json.loads((tmp_path / "out" / kind / f"{name}.json").read_text())
        installed = installed_description(package, kind, name)
        assert regenerated == installed, name
        type_name = f"{package}/{kind}/{name}"
        assert regenerated["type_description_msg"]["type_description"]["type_name"] == type_name
        assert rihs01(regenerated["type_description_msg"]) == hash_of(installed, type_name)


def parse_msg(text: str) -> tuple[list[tuple[str, str]], dict[str, int]]:
    """(type, name) fields and integer constants of a .msg text or one section of an .action
    text (``#`` comments dropped; ``TYPE NAME=VALUE`` is a constant)."""
    fields, constants = [], {}
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        kind, rest = line.split(None, 1)
        if "=" in rest:
            name, value = (s.strip() for s in rest.split("=", 1))
            constants[name] = int(value)
        else:
            fields.append((kind, rest.split()[0]))
    return fields, constants


def describe_in_clean_env(script: str, cwd: Path, installed_module: str) -> dict:
    """Run ``script`` (it prints one JSON object last, with the imported package's
    ``module`` file) in a child with an empty environment; its object, after checking that
    the module came from the venv's install of ``installed_module``."""
    import subprocess
    proc = subprocess.run([sys.executable, "-c", script], env={}, cwd=cwd,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    found: dict = json.loads(proc.stdout.strip().splitlines()[-1])
    site = Path(installed_module).parents[2]
    assert Path(found["module"]).resolve().is_relative_to(site.resolve())
    return found
