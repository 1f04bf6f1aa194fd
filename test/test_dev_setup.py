"""tools/dev.py setup says what it is doing while pip installs (issue 14: it printed nothing
for two minutes)."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

TOOLS = Path(__file__).resolve().parents[1] / "tools"


@pytest.fixture()
def dev(monkeypatch, tmp_path):
    monkeypatch.syspath_prepend(str(TOOLS))
    module = importlib.import_module("dev")
    monkeypatch.setattr(module, "VENV", tmp_path)
    return module


def _fake_python(tmp_path: Path, lines: list[str], rc: int = 0) -> Path:
    script = tmp_path / "fake_python"
    body = "".join(f"print({line!r})\n" for line in lines)
    script.write_text(f"#!{sys.executable}\n{body}raise SystemExit({rc})\n")
    script.chmod(0o755)
    return script


def test_pip_progress_is_printed_line_by_line(dev, tmp_path, capsys):
    py = _fake_python(tmp_path, ["Collecting qiskit>=2", "  Downloading qiskit.whl", "Collecting numpy",
                                 "Installing collected packages: numpy, qiskit",
                                 "Successfully installed numpy-2 qiskit-2"])
    dev.pip_install(py, ["-e", "."])
    out = capsys.readouterr().out
    assert "Collecting qiskit>=2" in out and "Collecting numpy" in out
    assert "installed 2 packages" in out and "2 packages collected" in out
    assert "Downloading" not in out          # the detail goes to the log only
    assert "Downloading qiskit.whl" in (tmp_path / "pip.log").read_text()


def test_a_failing_pip_raises_and_names_its_log(dev, tmp_path):
    py = _fake_python(tmp_path, ["ERROR: no such package"], rc=1)
    with pytest.raises(subprocess.CalledProcessError) as caught:
        dev.pip_install(py, ["nothing"])
    assert "pip.log" in str(caught.value.output)
