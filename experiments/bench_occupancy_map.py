"""Load time of occupancy-grid maps: the shipped office (100 x 100 cells) and the same office
drawn at ten times the resolution (1000 x 1000 cells of 0.04), read from files (YAML, PGM,
polygonising), with the polygons' vertex counts at three tolerances.

    python experiments/bench_occupancy_map.py          # the figures quoted in docs/maps.md
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from make_occupancy_map import YAML, office, write_pgm

from cct_drake.maps import load_map
from cct_drake.occupancy_grid import _load_cached

REPEATS = 5


def seconds(path: Path, tolerance: float | None) -> float:
    """Median wall time of :func:`load_map` over :data:`REPEATS` cold loads (cache cleared)."""
    times = []
    for _ in range(REPEATS):
        _load_cached.cache_clear()
        start = time.perf_counter()
        load_map(path, tolerance)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def vertices(world) -> tuple[int, int]:
    outline = world.workspace.outline
    return (4 if outline is None else len(outline.vertices),
            sum(len(o.vertices) for o in world.obstacles))


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        small = Path(folder) / "office.yaml"
        write_pgm(Path(folder) / "office.pgm", office())
        small.write_text(YAML)
        large = Path(folder) / "office_1000.yaml"
        write_pgm(Path(folder) / "office_1000.pgm", np.kron(office(), np.ones((10, 10),
                                                                                np.uint8)))
        large.write_text(YAML.replace("office.pgm", "office_1000.pgm")
                         .replace("resolution: 0.4", "resolution: 0.04"))
        for path, cell, label in ((small, 0.4, "100 x 100"), (large, 0.04, "1000 x 1000")):
            for cells in (0.0, 0.5, 1.0):
                tolerance = cells * cell
                world = load_map(path, tolerance)
                outline, obstacles = vertices(world)
                print(f"{label} cells, tolerance {cells:g} cell: {seconds(path, tolerance):.3f} s"
                      f" per load; workspace {outline} vertices, {len(world.obstacles)} "
                      f"obstacles with {obstacles} vertices")


if __name__ == "__main__":
    main()
