"""The documentation: the Sphinx site builds with warnings as errors (every cross-reference of
the docstrings resolved), its parameter table is the schema's, the docstring examples run, and
the README stays an entry page whose links lead somewhere."""

from __future__ import annotations

import doctest
import importlib
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "docs" / "source"
#: The README's first block: the two commands a newcomer runs first, unchanged.
TWO_COMMANDS = ["python3 tools/dev.py demo", "python3 tools/dev.py test"]


def _conf():
    spec = importlib.util.spec_from_file_location("docs_conf", SOURCE / "conf.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_sphinx_builds_without_a_warning(tmp_path):
    """``sphinx -W`` from scratch (no cached environment): a broken reference, a page outside
    the toctree or a malformed docstring fails the build."""
    pytest.importorskip("sphinx")
    pytest.importorskip("myst_parser")
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-E", "-q",
                           "-d", str(tmp_path / "doctrees"), "-b", "html", str(SOURCE),
                           str(tmp_path / "html")], cwd=ROOT, capture_output=True, text=True,
                          timeout=900)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-6000:]
    assert "WARNING" not in proc.stderr, proc.stderr[-6000:]
    html = (tmp_path / "html" / "node.html").read_text()
    assert "planning_timeout" in html and "gate_level_max_qubits" in html


def test_parameter_table_is_the_schema_with_planner_yaml_defaults():
    """Every declared parameter has one row, whose default is the one planner.yaml gives
    (read here with yaml directly, not through the package)."""
    from qlattice_planner.params import PARAMETERS

    pytest.importorskip("sphinx")
    rows = [line for line in _conf().parameter_table().splitlines() if line.startswith("| `")]
    names = [re.match(r"\| `([^`]+)`", row).group(1) for row in rows]
    assert sorted(names) == sorted(PARAMETERS)
    shipped = yaml.safe_load((ROOT / "config" / "planner.yaml").read_text())
    values = next(iter(shipped.values()))["ros__parameters"]
    for name, row in zip(names, rows):
        assert f"`{values[name]!r}`".replace("|", "\\|") in row, (name, row)


def _modules_with_examples() -> list[str]:
    found = []
    for path in sorted((ROOT / "qlattice_planner").rglob("*.py")):
        if ">>> " in path.read_text():
            rel = path.relative_to(ROOT).with_suffix("")
            found.append(".".join(rel.parts).removesuffix(".__init__"))
    return found


def test_docstring_examples_run():
    """The examples in the public API's docstrings (the reference scenario's 16 of 512, T = 4,
    13 qubits) are doctests, and they pass."""
    modules = _modules_with_examples()
    assert len(modules) >= 3, modules
    attempted = 0
    for name in modules:
        result = doctest.testmod(importlib.import_module(name), verbose=False, report=False)
        assert result.failed == 0, f"{name}: {result.failed} of {result.attempted} failed"
        attempted += result.attempted
    assert attempted >= 5


def test_readme_is_an_entry_page_with_the_two_commands_first():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 200
    first_block = text.split("```bash\n", 1)[1].split("```", 1)[0]
    assert [line.split("#")[0].strip() for line in first_block.splitlines()] == TWO_COMMANDS


@pytest.mark.parametrize("name", ["README.md", "CHANGELOG.md", "docs/benchmarks.md"])
def test_relative_links_lead_to_files(name):
    doc = ROOT / name
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", doc.read_text()):
        if "://" not in target:
            assert (doc.parent / target).exists(), f"{name}: {target}"


def test_every_page_is_in_the_toctree_and_every_page_exists():
    index = (SOURCE / "index.md").read_text()
    listed = {line.strip() for block in index.split("```{toctree}")[1:]
              for line in block.split("```", 1)[0].splitlines()
              if line.strip() and not line.strip().startswith(":")}
    pages = {p.stem for p in SOURCE.glob("*.md")} - {"index"}
    assert listed == pages


def test_benchmarks_md_has_one_section_per_recorded_script():
    """Each script's recorded block (between its markers) sits under its own ``## name``
    section, and each script appears once."""
    text = (ROOT / "docs" / "benchmarks.md").read_text()
    markers = re.findall(r"<!-- (\w+):begin -->", text)
    assert len(markers) == len(set(markers))
    for name in markers:
        assert f"<!-- {name}:end -->" in text, name
        before = text.split(f"<!-- {name}:begin -->", 1)[0]
        heading = re.findall(r"^## (\S+)", before, flags=re.M)
        assert heading and heading[-1].rstrip(":") == name, (name, heading[-1:])
