"""Maps: map_server loader, Moving AI loader, map -> lattice builder."""

from __future__ import annotations

import heapq
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qlattice_planner.maps import (
    LatticeGrid,
    MapData,
    MapError,
    MovingAIProblem,
    cell_to_scenario,
    downsample_any,
    inflate_mask,
    load_map_image,
    load_map_yaml,
    load_movingai_map,
    load_scenarios,
    map_to_occupied,
    occupied_map_cells,
    save_map_yaml,
    scenario_to_cell,
    window,
)

DATA = Path(__file__).resolve().parent / "data"
SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data"

#: Free / occupied / unknown pixel counts from ../shared/data/SOURCES.md.
EXPECTED = {
    "turtlebot3_world": ("map.yaml", 384, 384, 7_939, 795, 138_722),
    "nav2_depot": ("depot.yaml", 604, 307, 179_481, 5_947, 0),
    "nav2_warehouse": ("warehouse.yaml", 1006, 1674, 1_422_292, 30_951, 230_801),
    "nav2_smoothers_world": ("smoothers_world.yaml", 300, 300, 79_424, 10_576, 0),
    "f1tenth_vegas": ("vegas.yaml", 3000, 2248, 779_082, 5_964_918, 0),
    "lse_arena": ("lse_arena.yaml", 80, 60, 4_455, 345, 0),
}
SMALL = ("lse_arena", "nav2_smoothers_world")


def counts(m: MapData) -> tuple[int, int, int]:
    o = m.occupancy
    return int((o == 0).sum()), int((o == 100).sum()), int((o == -1).sum())


def check_map(folder: Path, name: str) -> MapData:
    yaml_name, w, h, free, occ, unk = EXPECTED[name]
    m = load_map_yaml(folder / yaml_name)
    assert (m.width, m.height) == (w, h)
    assert m.occupancy.dtype == np.int8
    assert counts(m) == (free, occ, unk)
    assert m.frame_id == "map"
    return m


# ----------------------------------------------------------------- map_server: real maps


@pytest.mark.parametrize("name", SMALL)
def test_small_maps_pixel_counts(name):
    m = check_map(DATA / "maps" / name, name)
    assert m.resolution_m == 0.05
    assert m.origin_xy_m == (0.0, 0.0)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_shared_maps_pixel_counts(name):
    folder = SHARED / "maps" / name
    if not folder.is_dir():
        pytest.skip(f"shared data set not present ({folder})")
    check_map(folder, name)


def test_origin_and_resolution_from_yaml():
    folder = SHARED / "maps" / "nav2_warehouse"
    if not folder.is_dir():
        pytest.skip(f"shared data set not present ({folder})")
    m = load_map_yaml(folder / "warehouse.yaml")
    assert m.resolution_m == 0.03 and m.origin_xy_m == (-15.1, -25.0)


def test_small_map_matches_image_flipped():
    """Row 0 of the map is the last (bottom) row of the image."""
    from PIL import Image
    folder = DATA / "maps" / "lse_arena"
    img = np.asarray(Image.open(folder / "lse_arena.pgm"))
    m = load_map_yaml(folder / "lse_arena.yaml")
    expected = np.where(img == 0, 100, np.where(img >= 205, 0, -1))  # p < 0.196 <=> v > 205.02
    np.testing.assert_array_equal(m.occupancy, expected[::-1])


# ----------------------------------------------------------------- map_server: hand-made files


def write_pgm(path: Path, pixels, maxval: int = 255, comment: str | None = "# made by a test",
              ascii_: bool = False) -> Path:
    pixels = np.asarray(pixels)
    h, w = pixels.shape
    header = ("P2" if ascii_ else "P5") + "\n"
    if comment:
        header += comment + "\n"
    header += f"{w} {h}\n{maxval}\n"
    if ascii_:
        body = "\n".join(" ".join(str(int(v)) for v in row) for row in pixels).encode()
    elif maxval > 255:
        body = pixels.astype(">u2").tobytes()
    else:
        body = pixels.astype(np.uint8).tobytes()
    path.write_bytes(header.encode() + body)
    return path


def write_yaml(path: Path, image: str = "map.pgm", **overrides) -> Path:
    keys = {"image": image, "resolution": 0.1, "origin": "[1.5, -2.0, 0.0]", "negate": 0,
            "occupied_thresh": 0.65, "free_thresh": 0.196}
    keys.update(overrides)
    lines = [f"{k}: {v}" for k, v in keys.items() if v is not ...]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_row_flip_top_left_black(tmp_path):
    pixels = np.full((3, 4), 254)
    pixels[0, 0] = 0  # top-left of the picture
    write_pgm(tmp_path / "map.pgm", pixels, comment="# CREATOR: test\n# second comment")
    m = load_map_yaml(write_yaml(tmp_path / "map.yaml"))
    assert (m.width, m.height) == (4, 3)
    assert m.occupancy[m.height - 1, 0] == 100
    assert m.occupancy[0, 0] == 0
    assert counts(m) == (11, 1, 0)
    assert m.origin_xy_m == (1.5, -2.0) and m.resolution_m == 0.1


def test_image_path_relative_to_yaml_folder(tmp_path, monkeypatch):
    sub = tmp_path / "maps"
    sub.mkdir()
    write_pgm(sub / "map.pgm", [[0, 254]])
    yaml_path = write_yaml(sub / "map.yaml")
    monkeypatch.chdir(tmp_path)  # the image is not in the working directory
    assert counts(load_map_yaml(Path("maps") / "map.yaml")) == (1, 1, 0)
    absolute = write_yaml(tmp_path / "abs.yaml", image=str(sub / "map.pgm"))
    assert counts(load_map_yaml(absolute)) == (1, 1, 0)
    assert counts(load_map_yaml(yaml_path)) == (1, 1, 0)


def test_trinary_thresholds_and_negate(tmp_path):
    # v:   0     89    90    204   205   206   255
    # p:   1.0 .6510 .6471 .2000 .1961 .1922 0.0
    values = [0, 89, 90, 204, 205, 206, 255]
    write_pgm(tmp_path / "map.pgm", [values])
    m = load_map_yaml(write_yaml(tmp_path / "map.yaml"))
    assert m.occupancy[0].tolist() == [100, 100, -1, -1, -1, 0, 0]
    # negate: p = v / 255
    m = load_map_yaml(write_yaml(tmp_path / "neg.yaml", negate=1))
    assert m.occupancy[0].tolist() == [0, -1, -1, 100, 100, 100, 100]
    m = load_map_yaml(write_yaml(tmp_path / "negb.yaml", negate="true"))
    assert m.occupancy[0].tolist() == [0, -1, -1, 100, 100, 100, 100]


def test_threshold_edges_are_exclusive(tmp_path):
    """p < free_thresh is free, occupied_thresh < p occupied; equality is unknown.

    p is computed as map_server does, 1.0 - shade in doubles: v = 153 gives exactly
    0.4 and v = 102 exactly 0.6, while v = 204 gives 0.19999999999999996 (not 0.2),
    so with free_thresh 0.2 it is free, as in map_server.
    """
    write_pgm(tmp_path / "map.pgm", [[153, 154, 102, 101, 204, 255, 0]])
    m = load_map_yaml(write_yaml(tmp_path / "a.yaml", free_thresh=0.4, occupied_thresh=0.6))
    assert m.occupancy[0].tolist() == [-1, 0, -1, 100, 0, 0, 100]
    m = load_map_yaml(write_yaml(tmp_path / "b.yaml", free_thresh=0.2, occupied_thresh=0.8))
    assert m.occupancy[0].tolist() == [-1, -1, -1, -1, 0, 0, 100]
    m = load_map_yaml(write_yaml(tmp_path / "c.yaml", free_thresh=0.0, occupied_thresh=1.0))
    assert m.occupancy[0].tolist() == [-1] * 7
    # negate flips p: v = 102 -> p 0.4, v = 153 -> 0.6
    m = load_map_yaml(write_yaml(tmp_path / "d.yaml", free_thresh=0.4, occupied_thresh=0.6,
                                 negate=1))
    assert m.occupancy[0].tolist() == [-1, 100, -1, 0, 100, 100, 0]


def test_scale_and_raw_modes(tmp_path):
    write_pgm(tmp_path / "map.pgm", [[0, 128, 200, 255, 50, 100, 101, 180]])
    m = load_map_yaml(write_yaml(tmp_path / "s.yaml", mode="scale", free_thresh=0.25))
    shade = np.array([0, 128, 200, 255, 50, 100, 101, 180]) / 255
    p = 1.0 - shade
    expected = np.where(p > 0.65, 100, np.where(p < 0.25, 0,
                        np.rint((p - 0.25) / (0.65 - 0.25) * 100)))
    assert m.occupancy[0].tolist() == expected.astype(int).tolist()
    assert 0 < m.occupancy[0, 1] < 100  # 128 -> p 0.498 -> in between
    m = load_map_yaml(write_yaml(tmp_path / "r.yaml", mode="raw"))
    assert m.occupancy[0].tolist() == [0, -1, -1, -1, 50, 100, -1, -1]


def test_png_rgb_and_alpha(tmp_path):
    from PIL import Image
    rgb = np.zeros((1, 4, 3), dtype=np.uint8)
    rgb[0, 0] = (255, 255, 255)         # white -> free
    rgb[0, 1] = (0, 0, 0)               # black -> occupied
    rgb[0, 2] = (255, 0, 0)             # mean 85 -> p 0.667 -> occupied
    rgb[0, 3] = (255, 255, 0)           # mean 170 -> p 0.333 -> unknown
    Image.fromarray(rgb).save(tmp_path / "rgb.png")
    m = load_map_yaml(write_yaml(tmp_path / "rgb.yaml", image="rgb.png"))
    assert m.occupancy[0].tolist() == [0, 100, 100, -1]
    # trinary mode averages alpha in: transparent white -> (3*255 + 0)/4 -> p 0.25 -> unknown
    la = np.array([[[255, 255], [255, 0], [0, 255]]], dtype=np.uint8)  # (grey, alpha)
    Image.fromarray(la).save(tmp_path / "la.png")
    assert Image.open(tmp_path / "la.png").mode == "LA"
    m = load_map_yaml(write_yaml(tmp_path / "la.yaml", image="la.png"))
    assert m.occupancy[0].tolist() == [0, -1, 100]
    # scale mode: any transparency -> unknown, colour alone otherwise
    m = load_map_yaml(write_yaml(tmp_path / "las.yaml", image="la.png", mode="scale"))
    assert m.occupancy[0].tolist() == [0, -1, 100]
    m = load_map_yaml(write_yaml(tmp_path / "lar.yaml", image="la.png", mode="raw"))
    assert m.occupancy[0].tolist() == [-1, -1, 0]


def test_grey_png_and_pgm_variants_agree(tmp_path):
    from PIL import Image
    rng = np.random.default_rng(3)
    pixels = rng.integers(0, 256, size=(7, 9)).astype(np.uint8)
    Image.fromarray(pixels).save(tmp_path / "g.png")
    write_pgm(tmp_path / "g.pgm", pixels)
    write_pgm(tmp_path / "a.pgm", pixels, ascii_=True)
    write_pgm(tmp_path / "w.pgm", pixels.astype(np.int64) * 257, maxval=65535, comment=None)
    ref = load_map_yaml(write_yaml(tmp_path / "g.yaml", image="g.pgm")).occupancy
    for image in ("g.png", "a.pgm", "w.pgm"):
        got = load_map_yaml(write_yaml(tmp_path / "x.yaml", image=image)).occupancy
        np.testing.assert_array_equal(got, ref, err_msg=image)


def test_save_load_round_trip(tmp_path):
    occ = np.array([[0, 10, 25, 26, 64, 65, 100, -1]], dtype=np.int8)
    m = MapData(occ, 0.05, (1.0, 2.0))
    image = save_map_yaml(m, tmp_path / "out.yaml")
    assert image == tmp_path / "out.pgm"
    back = load_map_yaml(tmp_path / "out.yaml")
    assert back.occupancy.tolist() == [[0, 0, -1, -1, -1, 100, 100, -1]]
    assert back.origin_xy_m == (1.0, 2.0) and back.resolution_m == 0.05
    # Nav2 map_saver's own default free_thresh 0.25 reloads its 205 grey as free
    save_map_yaml(m, tmp_path / "nav2.yaml", free_thresh=0.25)
    assert load_map_yaml(tmp_path / "nav2.yaml").occupancy.tolist() == \
        [[0, 0, 0, 0, 0, 100, 100, 0]]
    save_map_yaml(m, tmp_path / "raw.yaml", mode="raw")
    assert load_map_yaml(tmp_path / "raw.yaml").occupancy.tolist() == occ.tolist()
    save_map_yaml(m, tmp_path / "sc.yaml", mode="scale")
    assert load_map_yaml(tmp_path / "sc.yaml").occupancy[0, -1] == -1
    big = MapData(np.arange(-1, 101, dtype=np.int8).reshape(6, 17), 0.1)
    save_map_yaml(big, tmp_path / "big.yaml", mode="raw")
    np.testing.assert_array_equal(load_map_yaml(tmp_path / "big.yaml").occupancy, big.occupancy)


def test_load_map_image_direct(tmp_path):
    write_pgm(tmp_path / "m.pgm", [[0, 255]])
    m = load_map_image(tmp_path / "m.pgm", resolution_m=0.5, frame_id="world")
    assert m.occupancy.tolist() == [[100, 0]] and m.frame_id == "world"


@pytest.mark.parametrize("overrides, needle", [
    ({"image": ...}, "'image'"),
    ({"image": "''"}, "'image'"),
    ({"image": "missing.pgm"}, "missing.pgm"),
    ({"resolution": ...}, "'resolution'"),
    ({"resolution": 0}, "'resolution'"),
    ({"resolution": "-0.1"}, "'resolution'"),
    ({"resolution": ".nan"}, "'resolution'"),
    ({"resolution": "abc"}, "'resolution'"),
    ({"origin": "[0, 0]"}, "'origin'"),
    ({"origin": "[0, 0, 0.5]"}, "yaw"),
    ({"origin": "[a, 0, 0]"}, "'origin'"),
    ({"negate": ...}, "'negate'"),
    ({"negate": "maybe"}, "'negate'"),
    ({"occupied_thresh": ...}, "'occupied_thresh'"),
    ({"occupied_thresh": 1.5}, "'occupied_thresh'"),
    ({"free_thresh": ...}, "'free_thresh'"),
    ({"free_thresh": 0.9}, "'free_thresh'"),
    ({"mode": "fancy"}, "'mode'"),
    ({"mode": "scale", "free_thresh": 0.65}, "'free_thresh'"),
])
def test_yaml_errors(tmp_path, overrides, needle):
    write_pgm(tmp_path / "map.pgm", [[0, 255]])
    path = write_yaml(tmp_path / "bad.yaml", **overrides)
    with pytest.raises(MapError) as info:
        load_map_yaml(path)
    message = str(info.value)
    assert needle in message and "\n" not in message
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("content, needle", [
    (b"P5\n2 2\n255\n\x00", "truncated"),
    (b"P5\n2 x\n255\n", "header"),
    (b"P5\n2 1\n7\n\x00\x09", "maxval"),
    (b"not an image at all", "cannot decode"),
])
def test_image_errors(tmp_path, content, needle):
    (tmp_path / "map.pgm").write_bytes(content)
    with pytest.raises(MapError) as info:
        load_map_yaml(write_yaml(tmp_path / "m.yaml"))
    assert needle in str(info.value) and "map.pgm" in str(info.value)
    assert "\n" not in str(info.value)


def test_yaml_file_errors(tmp_path):
    with pytest.raises(MapError, match="nope.yaml"):
        load_map_yaml(tmp_path / "nope.yaml")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(MapError, match="mapping"):
        load_map_yaml(tmp_path / "list.yaml")
    (tmp_path / "broken.yaml").write_text("image: [unclosed\n")
    with pytest.raises(MapError, match="invalid YAML") as info:
        load_map_yaml(tmp_path / "broken.yaml")
    assert "\n" not in str(info.value)


# ----------------------------------------------------------------- Moving AI


def test_movingai_arena_map():
    m = load_movingai_map(DATA / "movingai" / "arena.map")
    assert (m.width, m.height) == (49, 49) and m.resolution_m == 1.0
    assert int((m.occupancy == 0).sum()) == 2054
    assert set(np.unique(m.occupancy).tolist()) == {0, 100}
    rows = (DATA / "movingai" / "arena.map").read_text().splitlines()[4:]
    for y in (0, 1, 10, 48):  # scenario y = 0 is the top row of the file
        for x in range(49):
            mx, my = scenario_to_cell(x, y, 49)
            assert (m.occupancy[my, mx] == 0) == (rows[y][x] == "."), (x, y)
            assert cell_to_scenario(mx, my, 49) == (x, y)


def test_movingai_scenarios_parse():
    problems = load_scenarios(DATA / "movingai" / "arena.map.scen")
    assert len(problems) == 160
    assert {p.bucket for p in problems} == set(range(16))
    p = problems[0]
    assert p == MovingAIProblem(0, "maps/dao/arena.map", 49, 49, (1, 11), (1, 12), 1.0)
    assert p.map_basename == "arena.map"
    assert p.start_cell == (1, 37) and p.goal_cell == (1, 36)
    assert problems[2].optimal_length == pytest.approx(3.41421)


def test_movingai_terrain_and_errors(tmp_path):
    path = tmp_path / "t.map"
    path.write_text("type octile\nheight 2\nwidth 4\nmap\n.GS@\nOTW.\n")
    m = load_movingai_map(path)
    assert m.occupancy.tolist() == [[100, 100, 100, 0], [0, 0, 0, 100]]
    bad = {
        "type octile\nheight 2\nwidth 4\nmap\n.GS@\n": "grid rows",
        "type octile\nheight 1\nwidth 4\nmap\n.GX@\n": "unknown terrain 'X'",
        "type octile\nheight 1\nwidth 4\nmap\n.G@\n": "width is 4",
        "type octile\nwidth 4\nmap\n....\n": "'height'",
        "type octile\nheight one\nwidth 4\nmap\n....\n": "'height'",
        "type octile\nheight 1\nwidth 4\n....\n": "bad header line",
    }
    for text, needle in bad.items():
        path.write_text(text)
        with pytest.raises(MapError) as info:
            load_movingai_map(path)
        assert needle in str(info.value) and "t.map" in str(info.value)
    scen = tmp_path / "t.map.scen"
    scen.write_text("version 1\n0\tt.map\t4\t2\t0\t0\t9\t1\t3.0\n")
    with pytest.raises(MapError, match="goal"):
        load_scenarios(scen)
    scen.write_text("version 1\n0\tt.map\t4\t2\t0\t0\n")
    with pytest.raises(MapError, match="9 columns"):
        load_scenarios(scen)
    scen.write_text("version 2\n")
    with pytest.raises(MapError, match="version"):
        load_scenarios(scen)


def octile_dijkstra(free: np.ndarray, start, goal) -> float:
    """8-connected shortest path, costs 1 and sqrt 2, no corner cutting; cells (mx, my)."""
    h, w = free.shape
    dist = {start: 0.0}
    heap = [(0.0, start)]
    moves = [(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if (dx, dy) != (0, 0)]
    while heap:
        d, (x, y) = heapq.heappop(heap)
        if (x, y) == goal:
            return d
        if d > dist[(x, y)]:
            continue
        for dx, dy in moves:
            nx, ny = x + dx, y + dy
            if not (0 <= nx < w and 0 <= ny < h and free[ny, nx]):
                continue
            if dx and dy and not (free[y, nx] and free[ny, x]):
                continue
            nd = d + (math.sqrt(2.0) if dx and dy else 1.0)
            if nd < dist.get((nx, ny), math.inf):
                dist[(nx, ny)] = nd
                heapq.heappush(heap, (nd, (nx, ny)))
    return math.inf


def test_movingai_optimal_lengths_reproduced():
    """Loader orientation + cell conversion reproduce the benchmark's optimal lengths."""
    m = load_movingai_map(DATA / "movingai" / "arena.map")
    free = m.occupancy == 0
    problems = load_scenarios(DATA / "movingai" / "arena.map.scen")
    chosen = problems[:20] + problems[20::14]
    assert max(p.bucket for p in chosen) >= 14
    for p in chosen:
        assert free[p.start_cell[1], p.start_cell[0]] and free[p.goal_cell[1], p.goal_cell[0]]
        length = octile_dijkstra(free, p.start_cell, p.goal_cell)
        assert length == pytest.approx(p.optimal_length, abs=1e-3), p


# ----------------------------------------------------------------- lattice builder


def brute_inflate(mask: np.ndarray, radius: float) -> np.ndarray:
    h, w = mask.shape
    out = mask.copy()
    ys, xs = np.nonzero(mask)
    r2 = (radius + 1e-9) ** 2
    for y in range(h):
        for x in range(w):
            for oy, ox in zip(ys, xs):
                if (x - ox) ** 2 + (y - oy) ** 2 <= r2:
                    out[y, x] = True
                    break
    return out


def brute_downsample(mask: np.ndarray, ratio: float) -> np.ndarray:
    h, w = mask.shape
    nx, ny = math.floor(w / ratio + 1e-9), math.floor(h / ratio + 1e-9)
    out = np.zeros((ny, nx), dtype=bool)
    for iy in range(ny):
        for ix in range(nx):
            for my in range(h):
                for mx in range(w):
                    # positive-area overlap of [m, m+1) with [i*ratio, (i+1)*ratio)
                    if (mask[my, mx]
                            and mx < (ix + 1) * ratio - 1e-9 and mx + 1 > ix * ratio + 1e-9
                            and my < (iy + 1) * ratio - 1e-9 and my + 1 > iy * ratio + 1e-9):
                        out[iy, ix] = True
    return out


masks = st.integers(1, 12).flatmap(lambda h: st.integers(1, 12).flatmap(
    lambda w: st.lists(st.booleans(), min_size=h * w, max_size=h * w).map(
        lambda v: np.array(v, dtype=bool).reshape(h, w))))


@settings(max_examples=60, deadline=None)
@given(mask=masks, radius=st.one_of(st.floats(0.0, 5.0), st.sampled_from(
    [1.0, 2.0, 5.0, 0.15 / 0.05, math.sqrt(2.0), math.sqrt(2.0) - 1e-15, math.sqrt(5.0) - 2e-9])))
def test_inflation_matches_brute_force(mask, radius):
    np.testing.assert_array_equal(inflate_mask(mask, radius), brute_inflate(mask, radius))


def test_inflation_disk_shape_and_exact_radius():
    mask = np.zeros((11, 11), dtype=bool)
    mask[5, 5] = True
    out = inflate_mask(mask, 5.0)
    # 3-4-5: distance exactly 5 is included (centre to centre, inclusive)
    assert out[5 + 4, 5 + 3] and out[5 + 3, 5 - 4] and out[0, 5] and out[5, 10]
    assert not out[0, 4] and not out[9, 9]
    assert int(out.sum()) == sum(1 for dx in range(-5, 6) for dy in range(-5, 6)
                                 if dx * dx + dy * dy <= 25)
    # float noise: 0.15 m / 0.05 m is 2.9999999999999996, still 3 cells
    m = MapData(np.where(mask, 100, 0).astype(np.int8), 0.05)
    grid = map_to_occupied(m, 0.05, robot_radius_m=0.15)
    assert grid.occupied[5, 8] and grid.occupied[8, 5] and not grid.occupied[5, 9]


@settings(max_examples=60, deadline=None)
@given(mask=masks, ratio=st.one_of(st.sampled_from([1.0, 2.0, 3.0, 1.5, 2.5]),
                                   st.floats(1.0, 4.0)))
def test_downsampling_any_occupied(mask, ratio):
    np.testing.assert_array_equal(downsample_any(mask, ratio), brute_downsample(mask, ratio))


def test_downsampling_integer_blocks_and_partial_edge():
    mask = np.zeros((5, 7), dtype=bool)
    mask[0, 0] = True     # lattice (0, 0)
    mask[3, 5] = True     # lattice (2, 1)
    mask[4, 6] = True     # in the dropped partial edge strip
    out = downsample_any(mask, 2.0)
    assert out.shape == (2, 3)
    assert out.tolist() == [[True, False, False], [False, False, True]]


def test_map_to_occupied_rules():
    occ = np.array([[0, 64, 65, 100], [-1, 0, 0, 0]], dtype=np.int8)
    m = MapData(occ, 0.5, (10.0, 20.0), "odom")
    g = map_to_occupied(m, 0.5)
    assert g.occupied.tolist() == [[False, False, True, True], [True, False, False, False]]
    assert (g.lattice_resolution_m, g.origin_xy_m, g.frame_id, g.source_size) == \
        (0.5, (10.0, 20.0), "odom", (4, 2))
    g = map_to_occupied(m, 0.5, allow_unknown=True, occupied_threshold=100)
    assert g.occupied.tolist() == [[False, False, False, True], [False, False, False, False]]
    assert map_to_occupied(m, 1.0).occupied.tolist() == [[True, True]]
    assert map_to_occupied(m, 1.0, allow_unknown=True, occupied_threshold=66).occupied.tolist() \
        == [[False, True]]
    assert occupied_map_cells(m).sum() == 3
    with pytest.raises(ValueError):
        g.occupied[0, 0] = False  # read-only


def test_lattice_grid_coordinates():
    m = MapData(np.zeros((40, 60), dtype=np.int8), 0.05, (-1.0, 2.0))
    g = map_to_occupied(m, 0.2)
    assert (g.width, g.height) == (15, 10)
    assert g.cell_center(0, 0) == pytest.approx((-0.9, 2.1))
    assert g.cell_center(14, 9) == pytest.approx((-1.0 + 14.5 * 0.2, 2.0 + 9.5 * 0.2))
    assert g.world_to_cell(-1.0, 2.0) == (0, 0)
    assert g.world_to_cell(-0.81, 2.39) == (0, 1)
    assert g.world_to_cell(-1.0 + 3.0 - 1e-9, 2.0 + 2.0 - 1e-9) == (14, 9)
    assert g.world_to_cell(-1.0 + 3.0, 2.5) is None
    assert g.world_to_cell(-1.01, 2.5) is None
    assert g.world_to_cell(0.0, float("nan")) is None
    for ix, iy in [(0, 0), (3, 7), (14, 9)]:
        assert g.world_to_cell(*g.cell_center(ix, iy)) == (ix, iy)
    assert g.is_occupied(-1, 0) and not g.is_occupied(0, 0)


def test_lattice_of_real_map_with_inflation():
    m = load_map_yaml(DATA / "maps" / "nav2_smoothers_world" / "smoothers_world.yaml")
    plain = map_to_occupied(m, 0.1)
    inflated = map_to_occupied(m, 0.1, robot_radius_m=0.2)
    assert plain.occupied.shape == (150, 150)
    assert (inflated.occupied >= plain.occupied).all()
    assert inflated.occupied.sum() > plain.occupied.sum()
    expected = downsample_any(brute_free_inflate(m.occupancy >= 65, 4.0), 2.0)
    np.testing.assert_array_equal(inflated.occupied, expected)


def brute_free_inflate(mask: np.ndarray, radius: float) -> np.ndarray:
    """Reference inflation by looping over disk offsets (not cells): fine for 300 x 300."""
    out = mask.copy()
    h, w = mask.shape
    r = int(radius)
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            if dx * dx + dy * dy > (radius + 1e-9) ** 2:
                continue
            src = mask[max(0, -dy):h - max(0, dy), max(0, -dx):w - max(0, dx)]
            out[max(0, dy):h - max(0, -dy), max(0, dx):w - max(0, -dx)] |= src
    return out


@pytest.mark.parametrize("kwargs, needle", [
    ({"lattice_resolution_m": 0.04}, "lattice_resolution_m"),
    ({"lattice_resolution_m": 0.0}, "lattice_resolution_m"),
    ({"lattice_resolution_m": float("inf")}, "lattice_resolution_m"),
    ({"lattice_resolution_m": 0.1, "occupied_threshold": 101}, "occupied_threshold"),
    ({"lattice_resolution_m": 0.1, "occupied_threshold": -1}, "occupied_threshold"),
    ({"lattice_resolution_m": 0.1, "robot_radius_m": -0.1}, "robot_radius_m"),
    ({"lattice_resolution_m": 10.0}, "smaller than one lattice cell"),
])
def test_map_to_occupied_errors(kwargs, needle):
    m = MapData(np.zeros((10, 10), dtype=np.int8), 0.05)
    with pytest.raises(MapError, match=needle):
        map_to_occupied(m, **kwargs)
    bad = MapData(np.zeros((10, 10), dtype=np.int8), float("nan"))
    with pytest.raises(MapError, match="resolution"):
        map_to_occupied(bad, 0.1)


def test_resolution_tolerance():
    m = MapData(np.zeros((10, 10), dtype=np.int8), 0.05)
    assert map_to_occupied(m, 0.05 - 1e-12).occupied.shape == (10, 10)
    assert map_to_occupied(m, 0.1 + 1e-15).occupied.shape == (5, 5)


def test_window_centred_and_clipped():
    occ = np.zeros((20, 30), dtype=bool)
    occ[10, 15] = True
    g = LatticeGrid(occ, 0.5, (1.0, -1.0), "map", (60, 40))
    sub, (ox, oy) = window(g, [(14, 9), (16, 11)], 7, 5)
    assert (sub.width, sub.height) == (7, 5) and (ox, oy) == (12, 8)
    assert sub.occupied[10 - oy, 15 - ox]
    assert sub.origin_xy_m == (1.0 + 12 * 0.5, -1.0 + 8 * 0.5)
    # the same world point is the same cell in both grids
    x, y = g.cell_center(15, 10)
    assert sub.world_to_cell(x, y) == (15 - ox, 10 - oy)
    # clipped to the grid corner
    sub, off = window(g, [(0, 0), (1, 1)], 6, 6)
    assert off == (0, 0) and sub.occupied.shape == (6, 6)
    sub, off = window(g, [(29, 19)], 6, 6)
    assert off == (24, 14)
    # a window larger than the grid is clipped to the grid
    sub, off = window(g, [(3, 3)], 50, 8)
    assert off == (0, 0) and (sub.width, sub.height) == (30, 8)
    # exactly fitting span
    sub, off = window(g, [(5, 2), (11, 6)], 7, 5)
    assert off == (5, 2)


@pytest.mark.parametrize("cells, size, needle", [
    ([(0, 0), (10, 0)], (5, 5), "span 11 cells in x"),
    ([(0, 0), (0, 9)], (5, 5), "span 10 cells in y"),
    ([], (5, 5), "no cells"),
    ([(30, 0)], (5, 5), "outside"),
    ([(0, 0)], (0, 5), "width"),
])
def test_window_errors(cells, size, needle):
    g = LatticeGrid(np.zeros((20, 30), dtype=bool), 1.0)
    with pytest.raises(MapError, match=needle):
        window(g, cells, *size)
