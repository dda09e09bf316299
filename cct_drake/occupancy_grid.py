"""ROS ``map_server`` occupancy grids (a YAML file and its PGM or PNG image) as polygon worlds.

The YAML is map_server's: ``image`` (a PGM or PNG path, relative to the YAML's folder),
``resolution`` (world units per cell), ``origin: [x, y, yaw]`` (the pose of the lower-left
pixel's outer corner; ``yaw`` counter-clockwise, in radians, rotates the grid about that
corner), ``negate``, ``occupied_thresh``, ``free_thresh`` and optionally ``mode``
(``trinary``, the default, ``scale`` or ``raw``). The image is a PGM, binary (``P5``)
or plain (``P2``), of 8 or 16 bits (a ``maxval`` other than 255 is scaled to 0..255 by
rounding), or a PNG, whose colours and alpha count as map_server counts them
(:func:`read_png`). Image row 0 is the top of the map (largest y).

A cell is free exactly when map_server would publish it as free (occupancy 0): in the
``trinary`` and ``scale`` modes when ``p < free_thresh`` with ``p = (255 - v) / 255`` (``p = v
/ 255`` with ``negate``) for its grey level ``v``, in the ``raw`` mode when its value
(``255 - v`` with ``negate``) is 0. Every other cell, occupied, unknown or (``scale``)
partly occupied, is blocked: the planners and the certificate treat unknown space as an
obstacle.

Polygonising (:func:`grid_world`): the free cells' union (shapely, cells joined through their
edges) is split into connected regions and the largest is kept; free cells in other regions
are unreachable from it and are left out. That region is simplified with tolerance ``t``
(Douglas-Peucker, topology preserving), eroded by ``t`` (a mitred inward buffer) and
intersected with the free cells. Douglas-Peucker moves a ring by at most ``t``, so the
erosion alone keeps the simplified region inside the free cells and the intersection then
changes nothing; but GEOS's topology-preserving simplifier may drop a ring's start vertex
farther than ``t`` (seen at ``t`` = 2 cells on the shipped example), and the intersection
makes the guarantee independent of that: the polygonised free space lies inside the free
cells, so every blocked cell is outside the workspace or inside an obstacle (tested), and the
certificate, which holds for the polygonised world, holds for the grid. Obstacles grow by
about ``2 t`` at most (narrow gaps close; never the other way). The
workspace is the kept region's outline, and each hole in it (a blocked component inside the
free region, with any free pockets it encloses) is one obstacle polygon, so no polygon has a
hole. The default ``t`` is one cell, the least round figure that flattens a 45-degree
staircase of cells (its inner corners lie 0.71 cell off the line through its outer ones; at
half a cell such an edge keeps every corner); ``t = 0`` keeps the cells' outlines exactly.
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

import numpy as np
import shapely
import yaml
from shapely import affinity

from cct_drake.config.base import load_yaml, yaml_problem
from cct_drake.files import file_key
from cct_drake.world import (
    MapError,
    World,
    check_world,
    finite_number,
    polygon_of_ring,
    read_map_text,
    workspace_of_outline,
)

MODES = ("trinary", "scale", "raw")
KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
"""The keys map_server requires (``mode`` is optional)."""


def read_pgm(path) -> np.ndarray:
    """The pixels of a PGM (``P5`` or ``P2``, 8 or 16 bits), ``(rows, cols)`` uint8 in 0..255.

    A ``maxval`` other than 255 is scaled to 0..255 by rounding (a 16-bit image's pixel then
    decides free or not within half an 8-bit level of ``free_thresh``, 0.2 %).

    Raises
    ------
    MapError
        An unreadable file, a bad header (magic, size, ``maxval`` not in 1..65535), a pixel
        above ``maxval``, or too few or too many pixels.
    """
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise MapError(f"{path}: cannot read the image ({err.strerror or err})") from None
    magic, fields, end = data[:2], [], 2
    if magic not in (b"P5", b"P2"):
        raise MapError(f"{path}: not a PGM image (expected magic P5 or P2, got {magic!r})")
    while len(fields) < 3:  # width, height, maxval, with '#' comments between
        while end < len(data) and data[end:end + 1].isspace():
            end += 1
        if data[end:end + 1] == b"#":
            end = data.find(b"\n", end) + 1 or len(data)
            continue
        start = end
        while end < len(data) and data[end:end + 1].isdigit():
            end += 1
        if start == end:
            raise MapError(f"{path}: bad PGM header (expected width, height and maxval)")
        fields.append(int(data[start:end]))
    width, height, maxval = fields
    if width < 1 or height < 1 or not 1 <= maxval <= 65535:
        raise MapError(f"{path}: bad PGM header ({width} x {height}, maxval {maxval}; PGM's "
                       "maxval is 1..65535)")
    if magic == b"P5":  # after maxval's one whitespace; two bytes, most significant first
        raw = data[end + 1:]
        dtype = np.dtype(">u2" if maxval > 255 else np.uint8)
        if len(raw) % dtype.itemsize:
            raise MapError(f"{path}: a 16-bit PGM has two bytes per pixel, got {len(raw)} "
                           "bytes")
        pixels = np.frombuffer(raw, dtype)
    else:
        text = b"\n".join(line.split(b"#")[0] for line in data[end:].splitlines())
        tokens = text.split()
        if not all(token.isdigit() for token in tokens):
            raise MapError(f"{path}: bad PGM pixel data (plain P2 pixels are decimal numbers)")
        pixels = np.array(tokens, dtype=np.int64)
    if pixels.size != width * height:
        raise MapError(f"{path}: expected {width * height} pixels ({width} x {height}), got "
                       f"{pixels.size}")
    if pixels.max() > maxval:
        raise MapError(f"{path}: a pixel value {pixels.max()} exceeds maxval {maxval}")
    return _as_8_bit(pixels, maxval).reshape(height, width)


def _as_8_bit(pixels: np.ndarray, maxval: int) -> np.ndarray:
    """Pixels of ``0..maxval`` as uint8 ``0..255``, rounded (unchanged when ``maxval`` is 255)."""
    if maxval != 255:
        pixels = (pixels.astype(np.int64) * 255 + maxval // 2) // maxval
    return pixels.astype(np.uint8)


PNG_MODES = ("1", "L", "LA", "P", "PA", "RGB", "RGBA", "I;16", "I;16B", "I;16L")
"""The Pillow image modes a PNG map may open as (bilevel, grey, palette, colour, 16-bit grey)."""


def read_png(path, mode: str = "trinary") -> np.ndarray:
    """The grey level map_server thresholds for each pixel of a PNG, ``(rows, cols)`` float in
    0..255 (read with Pillow).

    As ROS 2's ``nav2_map_server`` computes it: the mean of the red, green and blue channels
    (a grey image's level; a palette image's colours), and, in the ``trinary`` mode of an
    image with an alpha channel, of the opacity as a fourth channel (map_server averages alpha
    in there "to preserve existing behavior"); ROS 1's map_server does the same except that
    it reads a palette image's indices. A 16-bit grey image is scaled to 0..255 by rounding,
    as a PGM is.

    Raises
    ------
    MapError
        An unreadable file, not a PNG, or an image mode outside :data:`PNG_MODES`.
    """
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as image:
            image.load()
    except (OSError, UnidentifiedImageError) as err:
        raise MapError(f"{path}: cannot read the image ({err})") from None
    if image.format != "PNG" or image.mode not in PNG_MODES:
        raise MapError(f"{path}: expected a PNG of mode {'/'.join(PNG_MODES)}, got "
                       f"{image.format} of mode {image.mode}")
    if image.mode.startswith("I;16"):
        return _as_8_bit(np.asarray(image, dtype=np.int64), 65535).astype(float)
    has_alpha = image.mode in ("LA", "PA", "RGBA") or "transparency" in image.info
    pixels = np.asarray(image.convert("RGBA" if has_alpha else "RGB"), dtype=float)
    channels = 4 if has_alpha and mode == "trinary" else 3
    return pixels[..., :channels].mean(axis=-1)


def read_image(path, mode: str = "trinary") -> np.ndarray:
    """The grey levels (0..255) of a map image: a PGM (:func:`read_pgm`) or a PNG
    (:func:`read_png`, whose alpha channel counts in ``mode`` ``trinary``)."""
    if Path(path).suffix.lower() == ".png":
        return read_png(path, mode)
    return read_pgm(path).astype(float)


def read_map_yaml(path) -> dict:
    """The checked map_server settings of ``path``: ``image`` (resolved), ``resolution``,
    ``origin``, ``negate`` (bool), ``occupied_thresh``, ``free_thresh`` and ``mode``.

    Raises
    ------
    MapError
        Unreadable YAML (a key given twice, a syntax error: with its line), a missing or
        unknown key, a value out of range (``resolution`` not
        positive, thresholds not ``0 <= free_thresh < occupied_thresh <= 1``, ``negate`` not 0,
        1 or a bool, an unknown mode), or an image that is not a ``.pgm`` or ``.png`` file.
    """
    source = str(path)
    text = read_map_text(path)
    try:
        spec = load_yaml(text)
    except yaml.YAMLError as err:
        raise MapError(f"{source}: not valid YAML ({yaml_problem(err)})") from None
    if not isinstance(spec, dict):
        raise MapError(f"{source}: expected a map_server mapping with keys {list(KEYS)}")
    missing = [k for k in KEYS if k not in spec]
    if missing:
        raise MapError(f"{source}: missing map_server key(s) {missing}")
    unknown = sorted(set(spec) - set(KEYS) - {"mode"})
    if unknown:
        raise MapError(f"{source}: unknown key(s) {unknown}; map_server's are "
                       f"{[*KEYS, 'mode']}")
    resolution = finite_number(spec["resolution"], f"{source}: resolution")
    if not resolution > 0:
        raise MapError(f"{source}: resolution must be positive, got {resolution}")
    origin = spec["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        raise MapError(f"{source}: origin must be [x, y, yaw], got {origin!r}")
    origin = tuple(finite_number(o, f"{source}: origin") for o in origin)
    occupied, free = (finite_number(spec[k], f"{source}: {k}")
                      for k in ("occupied_thresh", "free_thresh"))
    if not 0 <= free < occupied <= 1:
        raise MapError(f"{source}: thresholds must satisfy 0 <= free_thresh < occupied_thresh "
                       f"<= 1, got free_thresh {free}, occupied_thresh {occupied}")
    if spec["negate"] not in (0, 1):  # True and False are 1 and 0
        raise MapError(f"{source}: negate must be 0, 1, true or false, got {spec['negate']!r}")
    mode = spec.get("mode", "trinary")
    if mode not in MODES:
        raise MapError(f"{source}: mode must be one of {list(MODES)}, got {mode!r}")
    if not isinstance(spec["image"], str) or Path(spec["image"]).suffix.lower() not in (
            ".pgm", ".png"):
        raise MapError(f"{source}: image must name a .pgm or .png file, got "
                       f"{spec['image']!r}")
    return {"image": str(Path(path).parent / spec["image"]), "resolution": resolution,
            "origin": origin, "negate": bool(spec["negate"]), "occupied_thresh": occupied,
            "free_thresh": free, "mode": mode}


def free_cells(pixels: np.ndarray, negate: bool, free_thresh: float,
               mode: str = "trinary") -> np.ndarray:
    """Which cells map_server publishes as free (occupancy 0), ``(rows, cols)`` bool.

    ``occupied_thresh`` is not needed: it only separates occupied from unknown (or, in
    ``scale`` mode, partly occupied) cells, and all of them are blocked here.
    """
    value = 255 - pixels.astype(float) if negate else pixels.astype(float)
    if mode == "raw":
        return value == 0
    return (255.0 - value) / 255.0 < free_thresh


def _cells_union(free: np.ndarray):
    """The union of the free cells' unit squares, in cell units: cell ``(r, c)`` is ``[c, c +
    1] x [rows - 1 - r, rows - r]`` (image row 0 on top). Runs along rows are joined first, so
    shapely unions a few rectangles per row, not every cell."""
    rows = free.shape[0]
    padded = np.pad(free, ((0, 0), (1, 1))).astype(np.int8)
    r_start, c_start = np.nonzero(np.diff(padded, axis=1) == 1)
    _, c_end = np.nonzero(np.diff(padded, axis=1) == -1)
    y0 = (rows - 1 - r_start).astype(float)
    boxes = shapely.box(c_start, y0, c_end, y0 + 1)
    return shapely.union_all(boxes)


def _largest(geometry):
    parts = [g for g in getattr(geometry, "geoms", [geometry]) if g.geom_type == "Polygon"
             and not g.is_empty]
    return max(parts, key=lambda g: g.area) if parts else None


def grid_world(free: np.ndarray, resolution: float, origin, tolerance: float | None = None,
               source: str = "occupancy grid") -> World:
    """The polygon world of a grid of free cells (see the module for the construction).

    Parameters
    ----------
    free : ndarray of bool, shape (rows, cols)
        Free cells, image row 0 on top.
    resolution : float
        The cell side, in world units.
    origin : (float, float, float)
        ``(x, y, yaw)`` of the lower-left cell's outer corner and the grid's rotation about it.
    tolerance : float, optional
        The simplification tolerance ``t`` in world units; default one cell (``resolution``).

    Raises
    ------
    MapError
        No free cell, or no free space left after simplification.
    """
    t = resolution if tolerance is None else float(tolerance)
    if not t >= 0:  # a negative one would grow the free space into blocked cells
        raise MapError(f"{source}: the simplification tolerance must be >= 0, got {t}")
    if not free.any():
        raise MapError(f"{source}: no free cell (every cell is occupied or unknown)")
    region = _largest(_cells_union(free))
    cells_t = t / resolution  # simplified and eroded in cell units, then placed
    eroded = region.simplify(cells_t, preserve_topology=True).buffer(-cells_t,
                                                                     join_style="mitre")
    # the intersection: see the module; simplify(0) drops the collinear vertices it leaves
    kept = _largest(eroded.intersection(region).simplify(0))
    if kept is None:
        raise MapError(f"{source}: no free space left after simplifying by tolerance {t:g} "
                       "(the free region is narrower than twice it); lower "
                       "problems.map_simplify_tolerance")
    x, y, yaw = origin
    c, s = math.cos(yaw), math.sin(yaw)
    placed = affinity.affine_transform(
        kept, [resolution * c, -resolution * s, resolution * s, resolution * c, x, y])
    workspace = workspace_of_outline(polygon_of_ring(placed.exterior.coords,
                                                     f"{source}: workspace"))
    obstacles = [(f"{source}: obstacle {i}", polygon_of_ring(ring.coords,
                                                             f"{source}: obstacle {i}"))
                 for i, ring in enumerate(placed.interiors)]
    return check_world(workspace, obstacles, None, source)


def load_occupancy_map(path, tolerance: float | None = None) -> World:
    """Read a map_server YAML and its PGM or PNG image and polygonise them (see the module);
    cached per version of both files and tolerance, since every sampled problem reads its map.

    Raises
    ------
    MapError
        A bad YAML or image (see :func:`read_map_yaml`, :func:`read_image`: :func:`read_pgm`,
        :func:`read_png`) or a grid without free space (:func:`grid_world`).
    """
    spec = read_map_yaml(path)
    try:
        image_key = file_key(spec["image"])
    except OSError:
        raise MapError(f"{path}: image {spec['image']} not found") from None
    return _load_cached(file_key(str(path)), image_key, tolerance)


def image_file(path) -> str:
    """The image path a map_server YAML names (resolved): part of the map's identity."""
    return read_map_yaml(path)["image"]


@lru_cache(maxsize=8)
def _load_cached(yaml_key: tuple, image_key: tuple, tolerance: float | None) -> World:
    spec = read_map_yaml(yaml_key[0])
    free = free_cells(read_image(image_key[0], spec["mode"]), spec["negate"],
                      spec["free_thresh"], spec["mode"])
    return grid_world(free, spec["resolution"], spec["origin"], tolerance, yaml_key[0])
