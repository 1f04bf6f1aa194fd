"""ROS map_server maps (yaml + image) to :class:`MapData`, and back.

The loader follows Nav2's ``nav2_map_server`` (``map_io.cpp``, Jazzy) rule for rule:

* yaml keys ``image`` (a relative path is resolved against the yaml's folder),
  ``resolution``, ``origin`` ``[x, y, yaw]``, ``negate`` (int or bool),
  ``occupied_thresh``, ``free_thresh`` are required; ``mode`` is optional
  (``trinary`` by default, ``scale`` or ``raw``).
* Every pixel is read as red, green and blue quantums (a grey image gives three
  equal ones); in trinary mode an image with an alpha channel also averages in
  the alpha (opacity 1 = opaque). ``shade`` = mean / max quantum, and the
  occupancy probability is ``p = shade`` if negate else ``1 - shade``.
* trinary: 100 if ``occupied_thresh < p``, else 0 if ``p < free_thresh``, else -1.
* scale: -1 if the pixel is not fully opaque, else 100 / 0 as in trinary, else
  ``rint((p - free) / (occ - free) * 100)``.
* raw: ``round(shade * 255)`` if it lies in 0..100, else -1 (negate ignored).
* Image row 0 is the top of the picture; map row 0 is the bottom, so rows are flipped.

The quantums are those of a 16-bit GraphicsMagick build (the one Ubuntu ships),
8-bit samples scaled by 257, so the floating-point comparisons at a threshold come
out as in map_server.

Deliberate differences from map_server, all of which raise :class:`MapError`:
a nonzero origin yaw (not supported here), a non-positive or non-finite resolution,
thresholds outside [0, 1] or ``free_thresh > occupied_thresh`` (``>=`` in scale
mode). map_server would load such files; a planner should not.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from ..results import ErrorCode, FixedCodeError
from .model import UNKNOWN, MapData

__all__ = ["MapError", "MAP_MODES", "load_map_yaml", "load_map_image", "read_image_quantums",
           "save_map_yaml"]

#: Map modes of map_server yaml files.
MAP_MODES = ("trinary", "scale", "raw")

#: Largest quantum of the emulated 16-bit GraphicsMagick build.
MAX_QUANTUM = 65535


class MapError(FixedCodeError, ValueError):
    """A map file or map parameter that cannot be used; the message is one line."""

    CODE = ErrorCode.INVALID_MAP


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


# --------------------------------------------------------------------------- images


def _pnm_tokens(data: bytes, count: int, where: str) -> tuple[list[int], int]:
    """The first ``count`` header integers after the magic, and the offset of the raster."""
    tokens: list[int] = []
    pos = 2
    n = len(data)
    while len(tokens) < count:
        while pos < n and data[pos] in b" \t\r\n\v\f":
            pos += 1
        if pos < n and data[pos:pos + 1] == b"#":
            while pos < n and data[pos] not in b"\r\n":
                pos += 1
            continue
        start = pos
        while pos < n and data[pos:pos + 1].isdigit():
            pos += 1
        if start == pos:
            raise MapError(f"{where}: malformed PNM header")
        tokens.append(int(data[start:pos]))
    return tokens, pos


def _read_pgm(data: bytes, where: str) -> tuple[np.ndarray, int]:
    """Grey samples [h, w] and maxval of a P2 (ASCII) or P5 (binary) PGM."""
    magic = data[:2]
    (width, height, maxval), pos = _pnm_tokens(data, 3, where)
    if width < 1 or height < 1:
        raise MapError(f"{where}: PGM size must be positive, got {width}x{height}")
    if not 1 <= maxval <= 65535:
        raise MapError(f"{where}: PGM maxval must be 1..65535, got {maxval}")
    count = width * height
    if magic == b"P5":
        pos += 1  # exactly one whitespace byte ends the header
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype("u1")
        raster = data[pos:pos + count * dtype.itemsize]
        if len(raster) < count * dtype.itemsize:
            raise MapError(f"{where}: PGM raster is truncated "
                           f"({len(raster)} of {count * dtype.itemsize} bytes)")
        samples = np.frombuffer(raster, dtype=dtype).astype(np.int64)
    else:  # P2
        fields = data[pos:].split()
        if len(fields) < count:
            raise MapError(f"{where}: PGM raster is truncated ({len(fields)} of {count} samples)")
        try:
            samples = np.array([int(f) for f in fields[:count]], dtype=np.int64)
        except ValueError as exc:
            raise MapError(f"{where}: bad PGM sample ({_one_line(exc)})") from None
    if samples.size and int(samples.max()) > maxval:
        raise MapError(f"{where}: PGM sample {int(samples.max())} exceeds maxval {maxval}")
    return samples.reshape(height, width), maxval


def _to_quantum(samples: np.ndarray, maxval: int) -> np.ndarray:
    """Samples scaled to 0..65535 (uint16) as GraphicsMagick's readers do."""
    if maxval == 255:
        return samples.astype(np.uint16) * np.uint16(257)
    if maxval == MAX_QUANTUM:
        return samples.astype(np.uint16)
    return np.floor(samples * (MAX_QUANTUM / maxval) + 0.5).astype(np.uint16)


def read_image_quantums(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray | None]:
    """Read an image as map_server sees it.

    Returns
    -------
    colour : ndarray of uint16, shape (height, width) or (height, width, 3)
        Quantums 0..65535 (8-bit samples times 257): one grey plane for a grey
        image (red = green = blue), else red, green and blue planes. Row 0 is the
        top row of the image.
    alpha : ndarray of uint16, shape (height, width), or None
        Alpha quantums (65535 = opaque) when the image has an alpha channel or a
        transparency key, else None.
    """
    path = Path(path)
    where = f"image file '{path}'"
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise MapError(f"{where}: cannot read ({_one_line(exc.strerror or exc)})") from None
    if data[:2] in (b"P2", b"P5"):
        grey, maxval = _read_pgm(data, where)
        return _to_quantum(grey, maxval), None
    try:
        from PIL import Image, UnidentifiedImageError
    except ImportError:  # pragma: no cover - pillow is a dependency
        raise MapError(f"{where}: pillow is required for non-PGM images") from None
    try:
        with Image.open(path) as img:
            img.load()
            return _pillow_quantums(img, where)
    except MapError:
        raise
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as exc:
        raise MapError(f"{where}: cannot decode image ({_one_line(exc)})") from None


def _pillow_quantums(img, where: str) -> tuple[np.ndarray, np.ndarray | None]:
    mode = img.mode
    if mode.startswith("I"):
        grey = np.asarray(img)
        if grey.ndim != 2 or (grey.size and (grey.min() < 0 or grey.max() > MAX_QUANTUM)):
            raise MapError(f"{where}: only 8- and 16-bit integer images are supported")
        return grey.astype(np.uint16), None
    if mode == "F":
        raise MapError(f"{where}: floating-point images are not supported")
    has_alpha = mode in ("LA", "La", "PA", "RGBA", "RGBa") or "transparency" in img.info
    if mode in ("L", "1") and not has_alpha:
        return _to_quantum(np.asarray(img.convert("L")), 255), None
    rgba = _to_quantum(np.asarray(img.convert("RGBA" if has_alpha else "RGB")), 255)
    colour = rgba[:, :, :3]
    if np.array_equal(colour[:, :, 0], colour[:, :, 1]) and \
            np.array_equal(colour[:, :, 1], colour[:, :, 2]):
        colour = colour[:, :, 0]
    alpha = np.ascontiguousarray(rgba[:, :, 3]) if has_alpha else None
    return np.ascontiguousarray(colour), alpha


def _classify(shade: np.ndarray, opaque: np.ndarray | None, mode: str, negate: bool,
              occupied_thresh: float, free_thresh: float) -> np.ndarray:
    """map_server's per-pixel rule on an array of shades (0 black .. 1 white)."""
    out = np.full(shade.shape, UNKNOWN, dtype=np.int8)
    if mode == "raw":
        percent = np.floor(shade * 255 + 0.5)  # std::round, shade >= 0
        ok = (percent >= 0) & (percent <= 100)
        out[ok] = percent[ok].astype(np.int8)
        return out
    occ = shade if negate else 1.0 - shade
    occupied = occupied_thresh < occ
    free = ~occupied & (occ < free_thresh)
    out[occupied] = 100
    out[free] = 0
    if mode == "scale":
        between = ~occupied & ~free
        scaled = np.rint((occ - free_thresh) / (occupied_thresh - free_thresh) * 100.0)
        out[between] = scaled[between].astype(np.int8)
        if opaque is not None:
            out[~opaque] = UNKNOWN
    return out


def load_map_image(image_path: str | os.PathLike, *, resolution_m: float,
                   origin_xy_m: tuple[float, float] = (0.0, 0.0), negate: bool = False,
                   occupied_thresh: float = 0.65, free_thresh: float = 0.196,
                   mode: str = "trinary", frame_id: str = "map") -> MapData:
    """Load an occupancy image with explicit map_server parameters (no yaml)."""
    where = f"image file '{image_path}'"
    _check_params(where, resolution_m, origin_xy_m, occupied_thresh, free_thresh, mode)
    colour, alpha = read_image_quantums(image_path)
    height, width = colour.shape[:2]
    if width < 1 or height < 1:
        raise MapError(f"{where}: image is empty")
    args = (mode, bool(negate), float(occupied_thresh), float(free_thresh))
    # trinary mode averages alpha in as a fourth plane
    alpha_plane = alpha if mode == "trinary" else None
    if colour.ndim == 2 and alpha_plane is None:
        # Grey: the sum of three equal quantums over three is the quantum itself, so
        # one table entry per quantum value gives exactly the per-pixel rule.
        table_opaque = _classify(np.arange(MAX_QUANTUM + 1) / MAX_QUANTUM, None, *args)
        cells = table_opaque[colour]
        if alpha is not None and mode == "scale":
            cells[alpha != MAX_QUANTUM] = UNKNOWN
    else:
        planes = [colour] * 3 if colour.ndim == 2 else [colour[:, :, i] for i in range(3)]
        if alpha_plane is not None:
            planes.append(alpha_plane)
        total = np.zeros((height, width), dtype=np.float64)
        for plane in planes:
            total += plane
        shade = (total / len(planes)) / MAX_QUANTUM
        opaque = None if alpha is None else (alpha == MAX_QUANTUM)
        cells = _classify(shade, opaque, *args)
    occupancy = np.ascontiguousarray(cells[::-1])
    return MapData(occupancy=occupancy, resolution_m=float(resolution_m),
                   origin_xy_m=(float(origin_xy_m[0]), float(origin_xy_m[1])), frame_id=frame_id)


# --------------------------------------------------------------------------- yaml


def _check_params(where: str, resolution, origin_xy, occupied_thresh, free_thresh, mode) -> None:
    if not _is_number(resolution) or not math.isfinite(resolution) or resolution <= 0:
        raise MapError(f"{where}: 'resolution' must be a positive finite number, "
                       f"got {resolution!r}")
    if len(origin_xy) < 2 or not all(_is_number(v) and math.isfinite(v) for v in origin_xy[:2]):
        raise MapError(f"{where}: 'origin' x and y must be finite numbers, "
                       f"got {list(origin_xy)!r}")
    if mode not in MAP_MODES:
        raise MapError(f"{where}: 'mode' must be one of {', '.join(MAP_MODES)}, got {mode!r}")
    for key, value in (("occupied_thresh", occupied_thresh), ("free_thresh", free_thresh)):
        if not _is_number(value) or not math.isfinite(value) or not 0.0 <= value <= 1.0:
            raise MapError(f"{where}: '{key}' must be a number in [0, 1], got {value!r}")
    if free_thresh > occupied_thresh or (mode == "scale" and free_thresh == occupied_thresh):
        rel = "<" if mode == "scale" else "<="
        raise MapError(f"{where}: 'free_thresh' ({free_thresh}) must be {rel} "
                       f"'occupied_thresh' ({occupied_thresh})")


def load_map_yaml(path: str | os.PathLike, frame_id: str = "map") -> MapData:
    """Load a ROS map_server map (yaml plus image) as map_server does.

    Parameters
    ----------
    path : path of the yaml file
    frame_id : frame of the map (map_server always stamps ``map``)

    Raises
    ------
    MapError
        On a missing or malformed yaml key, an unreadable image, or a nonzero yaw.
    """
    import yaml

    path = Path(path)
    where = f"map yaml '{path}'"
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        raise MapError(f"{where}: cannot read ({_one_line(reason)})") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise MapError(f"{where}: invalid YAML ({_one_line(exc)})") from None
    if not isinstance(doc, dict):
        raise MapError(f"{where}: top level must be a mapping, got {type(doc).__name__}")

    def required(key: str):
        if key not in doc or doc[key] is None:
            raise MapError(f"{where}: missing required key '{key}'")
        return doc[key]

    image = required("image")
    if not isinstance(image, str) or not image.strip():
        raise MapError(f"{where}: 'image' must be a non-empty file name, got {image!r}")
    image_path = Path(image) if os.path.isabs(image) else path.parent / image

    resolution = required("resolution")
    origin = required("origin")
    if not isinstance(origin, (list, tuple)) or len(origin) != 3:
        raise MapError(f"{where}: 'origin' must be a list [x, y, yaw] of 3 numbers, "
                       f"got {origin!r}")
    if not all(_is_number(v) and math.isfinite(v) for v in origin):
        raise MapError(f"{where}: 'origin' must hold 3 finite numbers, got {origin!r}")
    if origin[2] != 0:
        raise MapError(f"{where}: 'origin' yaw {origin[2]!r} is not supported (only 0)")

    negate = required("negate")
    if not isinstance(negate, (bool, int)):
        raise MapError(f"{where}: 'negate' must be 0, 1 or a boolean, got {negate!r}")
    occupied_thresh = required("occupied_thresh")
    free_thresh = required("free_thresh")
    mode = doc.get("mode", "trinary")
    if mode is None:
        mode = "trinary"
    _check_params(where, resolution, origin, occupied_thresh, free_thresh, mode)
    return load_map_image(image_path, resolution_m=float(resolution),
                          origin_xy_m=(float(origin[0]), float(origin[1])), negate=bool(negate),
                          occupied_thresh=float(occupied_thresh), free_thresh=float(free_thresh),
                          mode=mode, frame_id=frame_id)


# --------------------------------------------------------------------------- saving


def _write_pgm(path: Path, grey: np.ndarray, comment: str) -> None:
    header = f"P5\n# {comment}\n{grey.shape[1]} {grey.shape[0]}\n255\n".encode("ascii")
    path.write_bytes(header + np.ascontiguousarray(grey, dtype=np.uint8).tobytes())


def save_map_yaml(map_data: MapData, path: str | os.PathLike, *, mode: str = "trinary",
                  occupied_thresh: float = 0.65, free_thresh: float = 0.196,
                  image_format: str | None = None) -> Path:
    """Write a map as map_server yaml + image, as Nav2's map_saver does.

    trinary: unknown (or out of 0..100) -> 205, ``<= rint(free*100)`` -> 254,
    ``>= rint(occ*100)`` -> 0, else 205; scale: grey ``(100 - v) / 100`` and
    transparent unknown (PNG only); raw: the value itself, unknown -> 255.
    The image is written next to the yaml, named after it (``.pgm`` by default,
    ``.png`` for scale). Returns the image path.

    ``free_thresh`` defaults to 0.196 (ROS 1 map_saver's value), not Nav2's 0.25:
    with 0.25 the unknown grey 205 (p = 0.196) reloads as *free*.
    """
    path = Path(path)
    where = f"map yaml '{path}'"
    _check_params(where, map_data.resolution_m, map_data.origin_xy_m, occupied_thresh,
                  free_thresh, mode)
    fmt = (image_format or ("png" if mode == "scale" else "pgm")).lower()
    if fmt not in ("pgm", "png"):
        raise MapError(f"{where}: image_format must be 'pgm' or 'png', got {image_format!r}")
    if mode == "scale" and fmt != "png":
        raise MapError(f"{where}: mode 'scale' needs transparency; use image_format 'png'")
    cells = np.asarray(map_data.occupancy).astype(np.int16)[::-1]  # image row 0 = top
    invalid = (cells < 0) | (cells > 100)
    alpha = None
    if mode == "trinary":
        grey = np.full(cells.shape, 205, dtype=np.uint8)
        grey[cells >= int(np.rint(occupied_thresh * 100.0))] = 0
        grey[cells <= int(np.rint(free_thresh * 100.0))] = 254
        grey[invalid] = 205
    elif mode == "scale":
        grey = np.floor((100.0 - cells) / 100.0 * 255 + 0.5).clip(0, 255).astype(np.uint8)
        grey[invalid] = 128
        alpha = np.where(invalid, 0, 255).astype(np.uint8)
    else:
        grey = np.where(invalid, 255, cells).astype(np.uint8)
    image_path = path.with_suffix("." + fmt)
    try:
        if fmt == "pgm":
            _write_pgm(image_path, grey,
                       f"CREATOR: qlattice_planner {map_data.resolution_m:.3f} m/pix")
        else:
            from PIL import Image
            if alpha is None:
                Image.fromarray(grey).save(image_path)
            else:
                Image.fromarray(np.dstack([grey, grey, grey, alpha])).save(image_path)
        import yaml
        doc = {
            "image": image_path.name,
            "mode": mode,
            "resolution": float(map_data.resolution_m),
            "origin": [float(map_data.origin_xy_m[0]), float(map_data.origin_xy_m[1]), 0.0],
            "negate": 0,
            "occupied_thresh": float(occupied_thresh),
            "free_thresh": float(free_thresh),
        }
        path.write_text(yaml.safe_dump(doc, default_flow_style=None, sort_keys=False),
                        encoding="utf-8")
    except OSError as exc:
        raise MapError(f"{where}: cannot write ({_one_line(exc.strerror or exc)})") from None
    return image_path
