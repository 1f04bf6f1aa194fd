"""The demo picture (plots.demo): its title, one time label per place, the file written."""

from __future__ import annotations

import numpy as np

from qlattice_planner.plots.demo import DemoScene, arrival_labels, demo_title, plot_demo

FOUND = {"error_code": "NONE", "backend": "aer-statevector", "circuit_qubits": 18,
         "fidelity": "gate-level", "segments": 1, "planning_time_s": 0.5384}


def test_title_of_a_found_path_says_so_with_the_run_figures():
    assert demo_title(FOUND) == ("aer-statevector: path found\n18 circuit qubits (gate-level), "
                                 "1 segment(s), 538.4 ms")


def test_title_of_a_failed_plan_names_the_error_code():
    status = {"error_code": "NO_VALID_PATH", "backend": "aer-statevector"}
    assert demo_title(status) == "aer-statevector: no path (NO_VALID_PATH)"
    assert demo_title({}) == "?: no path (?)"


def test_a_turn_in_place_gets_one_label():
    xy = np.array([[0.25, 0.25], [0.25, 0.25], [0.5, 0.75], [0.75, 1.25]])
    assert arrival_labels(xy, (0.0, 0.0, 0.745, 1.491)) == [
        (0.25, 0.25, "0.00 s"), (0.5, 0.75, "0.74 s"), (0.75, 1.25, "1.49 s")]


def test_a_timed_turn_in_place_shows_its_span():
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 0.0]])
    assert arrival_labels(xy, (0.0, 1.0, 1.5, 2.0)) == [(0.0, 0.0, "0.00 s"),
                                                        (1.0, 0.0, "1.00-2.00 s")]


def test_no_poses_no_labels():
    assert arrival_labels(np.empty((0, 2)), ()) == []


def test_plot_demo_writes_the_png(tmp_path):
    occupied = np.zeros((8, 4), dtype=bool)
    occupied[3, 2] = True
    scene = DemoScene(occupied, 0.5, (0.0, 0.0), FOUND,
                      path_xy=np.array([[0.25, 0.25], [0.25, 0.25], [0.75, 0.75]]),
                      arrival_s=(0.0, 0.0, 0.7), obstacles=np.array([[1.25, 1.75]]),
                      start_xy=(0.25, 0.25), goal_xy=(0.75, 0.75))
    out = plot_demo(scene, tmp_path / "sub" / "demo.png")
    assert out == tmp_path / "sub" / "demo.png"
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    failed = DemoScene(occupied, 0.5, (0.0, 0.0), {"error_code": "TIMEOUT"})
    assert plot_demo(failed, tmp_path / "failed.png").is_file()
