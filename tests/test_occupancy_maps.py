"""ROS map_server occupancy grids: PGM and PNG reading, map_server's semantics, the polygonised
world (known answers, placement, never larger free space than the free cells), errors, the
shipped example, and certified plans checked against the grid's original cells."""

import math
import time
import zlib
from pathlib import Path

import numpy as np
import pytest
import shapely
from map_helpers import certified_plans
from typer.testing import CliRunner

from cct_drake.cli import app
from cct_drake.config import ConfigError, load_config
from cct_drake.dynamics import Dubins
from cct_drake.maps import MapError, load_map
from cct_drake.occupancy_grid import free_cells, grid_world, read_map_yaml, read_pgm, read_png
from cct_drake.problems import Polygon
from cct_drake.workflows import build

EXAMPLE = "experiments/maps/office.yaml"
HIDDEN = zlib.crc32(b"cct_drake occupancy grids, hidden seeds")
MAP_YAML = ("image: {image}\nresolution: {resolution}\norigin: {origin}\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\n")


def _write_map(folder, image, resolution=1.0, origin="[0.0, 0.0, 0.0]", name="m",
               yaml_text=None):
    """A P5 PGM of ``image`` (uint8, row 0 on top) and its map YAML in ``folder``."""
    image = np.asarray(image, np.uint8)
    (folder / f"{name}.pgm").write_bytes(
        f"P5\n{image.shape[1]} {image.shape[0]}\n255\n".encode() + image.tobytes())
    path = folder / f"{name}.yaml"
    path.write_text(yaml_text or MAP_YAML.format(image=f"{name}.pgm", resolution=resolution,
                                                 origin=origin))
    return path


def _free_space(world):
    ws = world.workspace
    outline = (shapely.Polygon(ws.outline.vertices) if ws.outline is not None
               else shapely.box(ws.xmin, ws.ymin, ws.xmax, ws.ymax))
    return outline.difference(shapely.union_all([shapely.Polygon(o.vertices)
                                                 for o in world.obstacles]))


def _cells(mask, resolution, origin):
    """The union of the cells where ``mask`` holds, placed as map_server places them (row 0
    on top, ``origin`` the lower-left corner; no yaw), straight from the definition."""
    rows = mask.shape[0]
    r, c = np.nonzero(mask)
    # unions in whole cells (exact: shared edges match), then scaled and moved
    cells = shapely.union_all(shapely.box(c, rows - 1 - r, c + 1, rows - r))
    return shapely.affinity.affine_transform(cells, [resolution, 0, 0, resolution, *origin[:2]])


def test_pgm_binary_and_plain_read_alike_with_comments_and_maxval_scaling(tmp_path):
    pixels = np.array([[0, 100, 205], [254, 255, 7]], np.uint8)
    (tmp_path / "a.pgm").write_bytes(b"P5\n# a comment\n3 2\n# another\n255\n" + pixels.tobytes())
    (tmp_path / "b.pgm").write_text("P2\n3 2 255 # comment\n0 100 205\n254 255 7 # end\n")
    np.testing.assert_array_equal(read_pgm(tmp_path / "a.pgm"), pixels)
    np.testing.assert_array_equal(read_pgm(tmp_path / "b.pgm"), pixels)
    (tmp_path / "c.pgm").write_text("P2\n3 1\n15\n0 8 15\n")  # 4-bit: scaled by rounding
    np.testing.assert_array_equal(read_pgm(tmp_path / "c.pgm"), [[0, 136, 255]])
    # 16-bit, binary (big-endian pairs) and plain: v * 255 / 65535, rounded
    wide = np.array([[0, 257 * 100, 65535], [128, 129, 257 * 254 + 128]], ">u2")
    (tmp_path / "d.pgm").write_bytes(b"P5\n3 2\n65535\n" + wide.tobytes())
    (tmp_path / "e.pgm").write_text("P2\n3 2\n65535\n" + " ".join(map(str, wide.ravel())))
    for name in ("d.pgm", "e.pgm"):
        np.testing.assert_array_equal(read_pgm(tmp_path / name), [[0, 100, 255], [0, 1, 254]])


def test_png_grey_levels_are_map_servers(tmp_path):
    """A PNG's grey level is the mean of red, green and blue, with the opacity as a fourth
    channel in the trinary mode only; a palette image's colours count; 16-bit grey is scaled
    as a PGM's."""
    from PIL import Image

    grey = np.array([[254, 205, 100], [0, 255, 7]], np.uint8)
    Image.fromarray(grey, "L").save(tmp_path / "g.png")
    np.testing.assert_array_equal(read_png(tmp_path / "g.png"), grey)
    Image.fromarray(np.array([[[255, 255, 252], [10, 20, 30]]], np.uint8), "RGB").save(
        tmp_path / "c.png")
    np.testing.assert_allclose(read_png(tmp_path / "c.png"), [[254.0, 20.0]])
    rgba = np.array([[[255, 255, 255, 0], [255, 255, 255, 255], [0, 0, 0, 255]]], np.uint8)
    Image.fromarray(rgba, "RGBA").save(tmp_path / "a.png")
    np.testing.assert_allclose(read_png(tmp_path / "a.png", "trinary"), [[191.25, 255, 63.75]])
    np.testing.assert_allclose(read_png(tmp_path / "a.png", "scale"), [[255, 255, 0]])
    palette = Image.fromarray(np.array([[0, 1]], np.uint8), "P")
    palette.putpalette([255, 255, 255, 0, 0, 0])
    palette.save(tmp_path / "p.png")
    np.testing.assert_allclose(read_png(tmp_path / "p.png"), [[255.0, 0.0]])
    wide = np.array([[0, 257 * 100, 65535, 257 * 254 + 128]], np.uint16)
    Image.fromarray(wide).save(tmp_path / "w.png")  # mode I;16
    np.testing.assert_array_equal(read_png(tmp_path / "w.png"), [[0, 100, 255, 254]])


def test_a_png_and_the_pgm_of_its_pixels_are_the_same_world(tmp_path):
    from PIL import Image

    Image.fromarray(read_pgm("experiments/maps/office.pgm"), "L").save(tmp_path / "office.png")
    text = Path(EXAMPLE).read_text()
    assert "office.pgm" in text
    (tmp_path / "office.yaml").write_text(text.replace("office.pgm", "office.png"))
    png, pgm = load_map(tmp_path / "office.yaml"), load_map(EXAMPLE)
    assert png.workspace == pgm.workspace and png.obstacles == pgm.obstacles
    assert len(pgm.obstacles) > 0
    (tmp_path / "office.png").write_bytes(b"not an image")
    with pytest.raises(MapError, match=r"office\.png: cannot read the image") as err:
        load_map(tmp_path / "office.yaml")
    assert "\n" not in str(err.value)
    Image.fromarray(np.full((4, 4), 254, np.uint8), "L").save(tmp_path / "office.png",
                                                              format="JPEG")
    with pytest.raises(MapError, match=r"expected a PNG .* got JPEG"):
        load_map(tmp_path / "office.yaml")


def test_free_cells_follow_map_server_thresholds_negate_and_modes():
    # p = (255 - v) / 255: 254 -> 0.0039 free; 205 -> 0.19608 (just above free_thresh 0.196:
    # unknown, map_saver's grey); 100 -> 0.608 (between: unknown); 0 -> 1.0 occupied
    values = np.array([[254, 205, 100, 0, 255]], np.uint8)
    expected = [[True, False, False, False, True]]
    np.testing.assert_array_equal(free_cells(values, False, 0.196), expected)
    np.testing.assert_array_equal(free_cells(values, False, 0.196, "scale"), expected)
    # negate: p = v / 255, so dark cells are free
    np.testing.assert_array_equal(free_cells(values, True, 0.196),
                                  [[False, False, False, True, False]])
    # a cell exactly at free_thresh is not free (map_server's test is p < free_thresh)
    at = np.array([[255 - 51]], np.uint8)  # p = 51/255 = 0.2
    assert not free_cells(at, False, 51 / 255)[0, 0]
    assert free_cells(at, False, 0.2001)[0, 0]
    # raw: the value (after negate) is the occupancy, free only at 0
    np.testing.assert_array_equal(free_cells(values, False, 0.196, "raw"),
                                  [[False, False, False, True, False]])
    np.testing.assert_array_equal(free_cells(values, True, 0.196, "raw"),
                                  [[False, False, False, False, True]])


def test_tiny_grid_known_polygons_at_tolerance_zero():
    """A 6 x 6 grid: the left column blocked, a 2 x 2 block, and a hollow 3 x 3 ring whose
    free centre is a pocket unreachable from the main region (so the ring is filled)."""
    free = np.ones((6, 6), bool)
    free[:, 0] = False
    free[1:3, 2:4] = False  # the block: rows 1-2, columns 2-3 -> y in [3, 5], x in [2, 4]
    world = grid_world(free, 1.0, (0.0, 0.0, 0.0), 0.0)
    assert world.workspace.outline is None  # the free region's outline is a rectangle
    assert world.workspace.as_array().tolist() == [1.0, 0.0, 6.0, 6.0]
    (block,) = world.obstacles
    assert shapely.Polygon(block.vertices).equals(shapely.box(2, 3, 4, 5))
    assert len(block.vertices) == 4  # collinear cell corners dropped

    free = np.ones((7, 7), bool)
    free[1:4, 1:4] = False
    free[2, 2] = True  # the pocket
    free[6, 3:] = False  # a notch in the outline: the workspace is a polygon
    world = grid_world(free, 1.0, (0.0, 0.0, 0.0), 0.0)
    assert shapely.Polygon(world.obstacles[0].vertices).equals(shapely.box(1, 3, 4, 6))
    outline = shapely.Polygon(world.workspace.outline.vertices)
    assert outline.equals(shapely.box(0, 0, 7, 7).difference(shapely.box(3, 0, 7, 1)))
    assert _free_space(world).area == pytest.approx(49 - 4 - 9)


def test_disconnected_free_regions_keep_the_largest():
    free = np.zeros((5, 9), bool)
    free[:, :5] = True  # 25 cells
    free[1:3, 7:9] = True  # 4 cells, apart
    free[0, 5] = False
    world = grid_world(free, 1.0, (0.0, 0.0, 0.0), 0.0)
    assert _free_space(world).area == pytest.approx(25)
    assert world.workspace.xmax == 5.0


def test_origin_resolution_and_rows_place_cells_as_map_server(tmp_path):
    """Image row 0 is the top; origin is the lower-left corner; resolution scales."""
    image = np.full((4, 6), 254, np.uint8)
    image[0, 0] = 0  # the top-left cell: x in [ox, ox + r], y in [oy + 3 r, oy + 4 r]
    image[3, 5] = 0  # the bottom-right cell
    world = load_map(_write_map(tmp_path, image, 0.5, "[2.0, -3.0, 0.0]"), 0.0)
    expected = shapely.box(2.0, -3.0, 5.0, -1.0).difference(
        shapely.box(2.0, -1.5, 2.5, -1.0)).difference(shapely.box(4.5, -3.0, 5.0, -2.5))
    assert shapely.Polygon(world.workspace.outline.vertices).equals(expected)
    assert world.obstacles == ()


def test_yaw_rotates_the_grid_about_its_origin(tmp_path):
    image = np.full((4, 6), 254, np.uint8)
    image[1:3, 2:4] = 0
    plain = load_map(_write_map(tmp_path, image, 0.5, "[1.0, 2.0, 0.0]", "plain"), 0.0)
    yaw = 0.3
    turned = load_map(_write_map(tmp_path, image, 0.5, f"[1.0, 2.0, {yaw}]", "turned"), 0.0)
    rotated = shapely.affinity.rotate(shapely.Polygon(plain.obstacles[0].vertices), yaw,
                                      origin=(1.0, 2.0), use_radians=True)
    assert shapely.Polygon(turned.obstacles[0].vertices).symmetric_difference(rotated).area \
        < 1e-12
    outline = shapely.Polygon(turned.workspace.outline.vertices)  # a turned rectangle
    box = shapely.affinity.rotate(shapely.box(1.0, 2.0, 4.0, 4.0), yaw, origin=(1.0, 2.0),
                                  use_radians=True)
    assert outline.symmetric_difference(box).area < 1e-12


@pytest.mark.parametrize("cells", [0.0, 0.5, 1.0, 2.0])
def test_polygonised_free_space_never_leaves_the_free_cells(cells):
    """Every blocked cell (occupied or unknown) of the example lies in an obstacle or outside
    the workspace, at tolerances 0 to 2 cells (2 cells is where GEOS's simplifier moves a
    ring farther than the tolerance, which the intersection with the free cells absorbs)."""
    spec = read_map_yaml(EXAMPLE)
    free = free_cells(read_pgm(spec["image"]), spec["negate"], spec["free_thresh"],
                      spec["mode"])
    world = load_map(EXAMPLE, cells * spec["resolution"])
    space = _free_space(world)
    assert space.intersection(_cells(~free, spec["resolution"], spec["origin"])).area < 1e-9
    # cell by cell: no blocked cell's inside (each shrunk by 1e-9) meets the free space
    rows = free.shape[0]
    r, c = np.nonzero(~free)
    res, (x0, y0, _) = spec["resolution"], spec["origin"]
    x, y = x0 + res * c, y0 + res * (rows - 1 - r)
    cells_inside = shapely.box(x + 1e-9, y + 1e-9, x + res - 1e-9, y + res - 1e-9)
    assert not shapely.intersects(space, cells_inside).any()
    # the free space kept: all of the largest free region at t = 0, less a band of about t
    # along its boundary otherwise
    largest = max(_cells(free, spec["resolution"], spec["origin"]).geoms, key=lambda g: g.area)
    if cells == 0:
        assert space.area == pytest.approx(largest.area, rel=1e-12)
    else:
        assert 0.8 * largest.area < space.area < largest.area


def test_example_loads_fast_and_samples_problems():
    start = time.perf_counter()
    world = load_map(EXAMPLE, 0.4 * 0.999)  # a tolerance no other test uses: not cached
    seconds = time.perf_counter() - start
    print(f"office.yaml (100 x 100 cells) polygonised in {seconds * 1e3:.1f} ms")
    assert seconds < 2.0
    assert len(world.obstacles) == 6 and all(isinstance(o, Polygon) for o in world.obstacles)
    cfg = load_config("experiments/configs/map_office.yaml")
    distribution = build.problem_distribution(cfg.problems)
    car = Dubins()
    rng = np.random.default_rng(HIDDEN)
    for _ in range(20):
        problem = distribution.sample(rng, car.initial_state)
        assert problem.free_clearance(problem.start[None], steps=0)[0] > 0
        assert np.hypot(*(np.asarray(problem.goal.center) - problem.start)) >= 12.0


def _ball_inside_free_cells(center, radius, free_region, tol=1e-9) -> bool:
    point = shapely.Point(center)
    return free_region.contains(point) and free_region.boundary.distance(point) >= radius - tol


@pytest.mark.slow
def test_certified_plans_on_the_grid_keep_their_balls_in_the_original_free_cells():
    """Plan on the tightened polygonised office, certify, then check every ball against the
    grid's own free cells (not the simplified polygons) and the last one in the goal."""
    cfg = load_config("experiments/configs/map_office.yaml")
    spec = read_map_yaml(EXAMPLE)
    free = free_cells(read_pgm(spec["image"]), spec["negate"], spec["free_thresh"],
                      spec["mode"])
    free_region = _cells(free, spec["resolution"], spec["origin"])
    certified = 0
    for problem, cert in certified_plans(cfg, Dubins(), 12, 0.6, HIDDEN):
        positions = problem.positions(cert.nominal_states)
        assert all(_ball_inside_free_cells(p, r, free_region)
                   for p, r in zip(positions, cert.radii, strict=True))
        goal = problem.goal
        assert math.hypot(*(positions[-1] - goal.center)) + cert.radii[-1] <= goal.radius + 1e-9
        certified += 1
    assert certified >= 5


@pytest.mark.parametrize("change, message", [
    (lambda d: d.update(yaml="resolution: 1.0\n"), r"missing map_server key\(s\) \['image'"),
    (lambda d: d.update(yaml=d["yaml"] + "colour: 3\n"), r"unknown key\(s\) \['colour'\]"),
    (lambda d: d.update(yaml=d["yaml"].replace("m.pgm", "none.pgm")),
     r"image .*none.pgm not found"),
    (lambda d: d.update(yaml=d["yaml"].replace("m.pgm", "m.bmp")),
     r"image must name a \.pgm or \.png"),
    (lambda d: d.update(yaml=d["yaml"].replace("0.196", "0.7")),
     r"0 <= free_thresh < occupied_thresh <= 1, got free_thresh 0.7"),
    (lambda d: d.update(yaml=d["yaml"].replace("resolution: 1.0", "resolution: 0")),
     r"resolution must be positive"),
    (lambda d: d.update(yaml=d["yaml"].replace("[0.0, 0.0, 0.0]", "[0.0, 0.0]")),
     r"origin must be \[x, y, yaw\]"),
    (lambda d: d.update(yaml=d["yaml"].replace("negate: 0", "negate: 2")), r"negate must be"),
    (lambda d: d.update(yaml=d["yaml"] + "mode: fuzzy\n"), r"mode must be one of"),
    (lambda d: d.update(yaml="image: [unclosed\n"), r"not valid YAML"),
    (lambda d: d.update(pgm=b"P6\n2 2\n255\n" + bytes(12)), r"not a PGM image"),
    (lambda d: d.update(pgm=b"P5\n2 two\n255\n" + bytes(4)), r"bad PGM header"),
    (lambda d: d.update(pgm=b"P5\n2 2\n65536\n" + bytes(8)), r"maxval is 1\.\.65535"),
    (lambda d: d.update(pgm=b"P5\n2 2\n65535\n" + bytes(7)), r"two bytes per pixel, got 7"),
    (lambda d: d.update(pgm=b"P5\n2 2\n255\n" + bytes(3)), r"expected 4 pixels .* got 3"),
    (lambda d: d.update(pgm=b"P2\n2 2\n15\n1 2 3 16\n"), r"pixel value 16 exceeds maxval 15"),
    (lambda d: d.update(pgm=b"P2\n2 2\n255\n1 2 x 4\n"), r"bad PGM pixel data"),
    (lambda d: d.update(pgm=b"P5\n2 2\n255\n" + bytes(4)), r"no free cell"),
])
def test_bad_grids_are_one_line_errors_naming_the_file(tmp_path, change, message):
    parts = {"yaml": MAP_YAML.format(image="m.pgm", resolution=1.0, origin="[0.0, 0.0, 0.0]"),
             "pgm": b"P5\n2 2\n255\n" + bytes([254] * 4)}
    change(parts)
    (tmp_path / "m.pgm").write_bytes(parts["pgm"])
    path = tmp_path / "m.yaml"
    path.write_text(parts["yaml"])
    with pytest.raises(MapError, match=message) as err:
        load_map(path)
    assert "\n" not in str(err.value) and str(tmp_path) in str(err.value)


@pytest.mark.parametrize("text, message", [
    (MAP_YAML.format(image="m.pgm", resolution=1.0, origin="[0.0, 0.0, 0.0]")
     + "resolution: 0.05\n", "not valid YAML (duplicate key 'resolution' (line 7))"),
    ("image: m.pgm\nresolution: 1.0\norigin: [0.0, 0.0\nnegate: 0\n", ", line 4)"),
])
def test_a_duplicate_key_or_a_syntax_error_in_a_map_yaml_names_its_line(tmp_path, text,
                                                                        message):
    path = _write_map(tmp_path, np.full((2, 2), 254), yaml_text=text)
    with pytest.raises(MapError) as err:
        read_map_yaml(path)
    assert str(err.value).startswith(f"{path}: not valid YAML (")
    assert str(err.value).endswith(message) and "\n" not in str(err.value)


def test_tolerance_errors_and_the_config_key(tmp_path):
    image = np.full((6, 6), 254, np.uint8)
    image[:, 3] = 0  # a 3-cell-wide half (kept, the larger) and a 2-cell-wide one
    path = _write_map(tmp_path, image)
    with pytest.raises(MapError, match=r"no free space left after simplifying by tolerance 2"):
        load_map(path, 2.0)
    with pytest.raises(MapError, match=r"tolerance must be >= 0"):
        load_map(path, -0.1)
    with pytest.raises(MapError, match=r"applies to occupancy grids only"):
        load_map("experiments/maps/corridor.wkt", 0.5)
    config = tmp_path / "c.yaml"
    body = ("system: {name: dubins, betas: [0.05]}\nproblems:\n  map: m.yaml\n"
            "  n_obstacles: 0\n  goal_radius: 0.5\n  min_goal_distance: 1.0\n")
    config.write_text(body + "  map_simplify_tolerance: 0.0\n")
    cfg = load_config(config)
    assert cfg.problems.model_dump(mode="json")["map_simplify_tolerance"] == 0.0
    assert _free_space(cfg.problems.world()).area == pytest.approx(18)
    config.write_text(body)
    assert "map_simplify_tolerance" not in load_config(config).problems.model_dump()
    config.write_text(body + "  map_simplify_tolerance: 2.0\n")
    with pytest.raises(ConfigError, match=r"problems\.map: .*no free space left"):
        load_config(config)
    config.write_text(body.replace("m.yaml", "../w.wkt") + "  map_simplify_tolerance: 0.1\n")
    (tmp_path.parent / "w.wkt").write_text("workspace: POLYGON ((0 0, 9 0, 9 9, 0 9, 0 0))\n")
    with pytest.raises(ConfigError, match=r"problems\.map: .*w\.wkt: a simplification "
                       r"tolerance applies to occupancy grids only"):
        load_config(config)
    config.write_text("system: {name: dubins, betas: [0.05]}\n"
                      "problems: {map_simplify_tolerance: 0.1}\n")
    with pytest.raises(ConfigError, match=r"map_simplify_tolerance: there is no map"):
        load_config(config)


def test_a_bad_grid_is_exit_code_2_on_the_command_line(tmp_path):
    (tmp_path / "m.yaml").write_text(MAP_YAML.format(image="gone.pgm", resolution=1.0,
                                                     origin="[0.0, 0.0, 0.0]"))
    config = tmp_path / "c.yaml"
    config.write_text("system: {name: dubins, betas: [0.05]}\nproblems: {map: m.yaml}\n")
    result = CliRunner().invoke(app, ["solve", str(config), "--problem", "0", "--alpha", "0.5"])
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "gone.pgm not found" in lines[0]


def test_an_edited_image_at_the_same_path_is_another_identity(tmp_path):
    image = np.full((8, 8), 254, np.uint8)
    image[2:4, 2:4] = 0
    _write_map(tmp_path, image)
    config = tmp_path / "c.yaml"
    config.write_text("system: {name: dubins, betas: [0.05]}\nproblems:\n  map: m.yaml\n"
                      "  n_obstacles: 0\n  goal_radius: 0.5\n  min_goal_distance: 1.0\n")
    before = build.problems_identity(load_config(config).problems)
    image[5, 5] = 0
    _write_map(tmp_path, image)  # the YAML's bytes are unchanged
    after = build.problems_identity(load_config(config).problems)
    assert after["map_sha256"] == before["map_sha256"]
    assert after["map_image_sha256"] != before["map_image_sha256"]
