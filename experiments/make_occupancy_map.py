"""Draw the shipped occupancy-grid example, experiments/maps/office.{yaml,pgm}.

A 100 x 100 grid of 0.4 cells (a 40 x 40 map centred on the origin), in map_saver's colours
(254 free, 0 occupied, 205 unknown) and thresholds: an office's outer wall with unknown space
outside it, a divider wall from the south wall, a diagonal wall (a staircase of cells, which
the simplification flattens), two shelves, a round table, a hollow pillar (its free inside
is unreachable, so it is filled), a patch of unknown cells on the floor and a free patch
outside the wall (unreachable, left out).

    python experiments/make_occupancy_map.py   # rewrites the two files
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

FREE, OCCUPIED, UNKNOWN = 254, 0, 205
SIZE = 100
MAPS = Path(__file__).parent / "maps"
YAML = """\
# An office drawn by experiments/make_occupancy_map.py (a ROS map_server map).
image: office.pgm
resolution: 0.4
origin: [-20.0, -20.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
"""


def office() -> np.ndarray:
    """The image, ``(100, 100)`` uint8, row 0 on top (north)."""
    image = np.full((SIZE, SIZE), UNKNOWN, np.uint8)
    rows, cols = np.mgrid[:SIZE, :SIZE]
    image[4:96, 4:96] = OCCUPIED  # the outer wall, 2 cells thick
    image[6:94, 6:94] = FREE
    image[70:94, 48:50] = OCCUPIED  # a divider from the south wall
    diagonal = (np.abs((rows - 20) - (cols - 22)) <= 1) & (rows >= 20) & (rows <= 42)
    image[diagonal] = OCCUPIED
    image[60:64, 12:34] = OCCUPIED  # shelves
    image[60:64, 62:86] = OCCUPIED
    image[(rows - 30) ** 2 + (cols - 72) ** 2 <= 25] = OCCUPIED  # a round table
    image[78:88, 70:80] = OCCUPIED  # a hollow pillar
    image[80:86, 72:78] = FREE
    image[44:48, 80:84] = UNKNOWN  # floor the robot never saw
    image[0:3, 40:60] = FREE  # outside the wall: unreachable
    return image


def write_pgm(path: Path, image: np.ndarray) -> None:
    """``image`` as a binary (P5) 8-bit PGM."""
    header = f"P5\n# CREATOR: experiments/make_occupancy_map.py\n{image.shape[1]} " \
             f"{image.shape[0]}\n255\n"
    path.write_bytes(header.encode() + image.tobytes())


def main() -> None:
    write_pgm(MAPS / "office.pgm", office())
    (MAPS / "office.yaml").write_text(YAML)


if __name__ == "__main__":
    main()
