"""Maps and polygon worlds: reading and checking maps, sampling, every planner, the certificate."""

import json
import zlib
from pathlib import Path

import numpy as np
import pytest
import shapely
from map_helpers import certified_plans

from cct_drake.config import ConfigError, load_config, parse_config
from cct_drake.conformal import certify
from cct_drake.dynamics import Dubins
from cct_drake.maps import MapError, free_area, load_map
from cct_drake.problems import Circle, PlanningProblem, Polygon, Workspace
from cct_drake.workflows import build

MAPS = {"warehouse": "experiments/maps/warehouse.geojson",
        "corridor": "experiments/maps/corridor.wkt"}
# Seeds no development run used: derived from a fixed string, not tuned.
HIDDEN = zlib.crc32(b"cct_drake polygon maps, hidden seeds")


def _shape(item):
    if isinstance(item, Circle):
        return shapely.Point(item.center).buffer(item.radius, quad_segs=256)
    return shapely.Polygon(item.vertices)


def _balls_pass_shapely(problem: PlanningProblem, states, radii) -> bool:
    """Independent check of eq. alpha-certified: each ball in the workspace and clear of every
    obstacle, the last one inside the goal (distances, so no polygonised ball is needed)."""
    ws = problem.workspace
    outline = (shapely.Polygon(ws.outline.vertices) if ws.outline is not None
               else shapely.box(ws.xmin, ws.ymin, ws.xmax, ws.ymax))
    shapes = [_shape(o) for o in problem.obstacles]
    tol = 1e-9
    for p, r in zip(problem.positions(states), radii, strict=True):
        point = shapely.Point(p)
        if not outline.contains(point) or outline.exterior.distance(point) < r - tol:
            return False
        for obstacle, shape in zip(problem.obstacles, shapes, strict=True):
            if isinstance(obstacle, Circle):
                gap = np.hypot(*(p - obstacle.center)) - obstacle.radius
            else:
                gap = -1.0 if shape.contains(point) else shape.exterior.distance(point)
            if gap < r - tol:
                return False
    end, r = shapely.Point(problem.positions(states[-1])), radii[-1]
    goal = problem.goal
    if isinstance(goal, Polygon):
        region = shapely.Polygon(goal.vertices)
        return region.contains(end) and region.exterior.distance(end) >= r - tol
    return np.hypot(*(np.asarray(end.coords[0]) - goal.center)) + r <= goal.radius + tol


@pytest.fixture(scope="module")
def car():
    return Dubins()


def _config(name, **problems):
    cfg = load_config(f"experiments/configs/map_{name}.yaml")
    return cfg.updated({"problems": problems}) if problems else cfg


@pytest.mark.parametrize("name", sorted(MAPS))
def test_shipped_maps_load_and_sample(name, car):
    world = load_map(MAPS[name])
    assert world.obstacles and free_area(world) > 0
    distribution = build.problem_distribution(_config(name).problems)
    rng = np.random.default_rng(HIDDEN)
    for _ in range(20):
        problem = distribution.sample(rng, car.initial_state)
        assert problem.free_clearance(problem.start[None], steps=0)[0] > 0
        assert np.hypot(*(np.asarray(problem.goal.center) - problem.start)) >= \
            distribution.min_goal_distance
        assert len(problem.polygons) >= 2


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(MAPS))
def test_certified_plans_on_maps_pass_an_independent_shapely_check(name, car):
    """RRT plans on the tightened map, certified by the shared certificate, re-checked."""
    certified = 0
    for problem, cert in certified_plans(_config(name), car, 25, 0.6, HIDDEN):
        assert _balls_pass_shapely(problem, cert.nominal_states, cert.radii)
        certified += 1
    assert certified >= 10


def _polygon_problem(goal=None, outline=True, wall=True) -> PlanningProblem:
    """A non-convex wall between start and goal in a non-convex workspace (or, for a local
    optimizer from the straight line, a non-convex dart across the line instead)."""
    wall = (Polygon(((9, 3), (11, 3), (11, 14), (14, 14), (14, 16), (9, 16))) if wall
            else Polygon(((11, 9), (14, 9.5), (12, 12), (12.5, 10.5))))
    ws = (Workspace.of_polygon(Polygon(((0, 0), (25, 0), (25, 25), (12, 25), (12, 22),
                                        (0, 22)))) if outline else Workspace(0, 0, 25, 25))
    goal = goal or Circle((20.0, 10.0), 3.0)
    return PlanningProblem(ws, (wall, Circle((17.0, 4.0), 1.0)), np.array([3.0, 10.0, 0.0]),
                           goal, 500)


@pytest.mark.slow
@pytest.mark.parametrize("planner_name", ["rrt", "trajopt", "rrt+trajopt", "ompl-rrt"])
@pytest.mark.parametrize("goal", ["disc", "polygon"])
def test_every_planner_plans_on_polygons_and_is_certified(planner_name, goal, car):
    if planner_name == "ompl-rrt":
        pytest.importorskip("ompl", reason="OMPL's Python bindings are an optional extra")
    goal_shape = None if goal == "disc" else Polygon(((18, 7), (23, 7), (23, 13), (20, 11),
                                                       (18, 13)))
    problem = _polygon_problem(goal_shape, wall=planner_name != "trajopt")
    cfg = parse_config({"system": {"name": "dubins", "betas": [0.05]}})
    planner = build.make_planner(cfg.planner_named(planner_name), car)
    q = 0.4
    found = 0
    for seed in range(3):
        result = planner.plan(problem.tightened(q), np.random.default_rng(HIDDEN + seed))
        if not result.found:
            continue
        found += 1
        cert = certify(result.controls, problem, car, q)
        assert cert.certified, cert.reason
        assert _balls_pass_shapely(problem, cert.nominal_states, cert.radii)
    assert found >= 1


def test_problem_json_describes_polygons_and_round_trips():
    problem = _polygon_problem(Polygon(((18, 7), (23, 7), (23, 13), (18, 13))))
    data = json.loads(json.dumps(problem.to_dict()))
    assert data["obstacles"] == [[17.0, 4.0, 1.0]]
    assert data["polygons"][0][0] == [9.0, 3.0] and len(data["polygons"][0]) == 6
    assert len(data["workspace_polygon"]) == 6 and len(data["goal"]["polygon"]) == 4
    back = PlanningProblem.from_dict(data)
    points = np.random.default_rng(0).uniform(0, 25, size=(100, 2))
    np.testing.assert_array_equal(back.free_clearance(points, steps=0),
                                  problem.free_clearance(points, steps=0))
    np.testing.assert_array_equal(back.goal_clearance(points, steps=0),
                                  problem.goal_clearance(points, steps=0))


def _geojson(tmp_path, features):
    path = tmp_path / "world.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"role": role, "name": name, **extra},
         "geometry": geometry} for role, name, geometry, extra in features]}))
    return path


def _poly(ring):
    return {"type": "Polygon", "coordinates": [[*ring, ring[0]]]}


HALL = ("workspace", "hall", _poly([[0, 0], [10, 0], [10, 10], [0, 10]]), {})


@pytest.mark.parametrize("feature, message", [
    (("obstacle", "bowtie", _poly([[1, 1], [3, 3], [3, 1], [1, 3]]), {}),
     "bowtie: not a simple polygon"),
    (("obstacle", "sliver", {"type": "Polygon", "coordinates": [[[1, 1], [2, 2], [1, 1]]]}, {}),
     "sliver: a polygon needs at least 3 vertices"),
    (("obstacle", "far", _poly([[20, 20], [22, 20], [22, 22]]), {}),
     "far: the obstacle is not inside the workspace"),
    (("obstacle", "all", _poly([[0, 0], [10, 0], [10, 10], [0, 10]]), {}),
     "the obstacles leave no free space"),
    (("goal", "buried", {"type": "Point", "coordinates": [5, 5]}, {"radius": 0.5}),
     "buried: the goal lies inside obstacles"),
    (("shelf", "typo", _poly([[1, 1], [2, 1], [2, 2]]), {}), "role must be one of"),
    (("obstacle", "ring", {"type": "Polygon", "coordinates": [
        [[1, 1], [3, 1], [3, 3], [1, 3], [1, 1]], [[1.5, 1.5], [2, 1.5], [2, 2], [1.5, 1.5]]]},
      {}), "ring: a polygon with holes is a workspace only"),
])
def test_bad_maps_are_one_line_errors_naming_the_feature(tmp_path, feature, message):
    block = ("obstacle", "block", _poly([[4, 4], [6, 4], [6, 6], [4, 6]]), {})
    path = _geojson(tmp_path, [HALL, block, feature])
    with pytest.raises(MapError, match=message) as err:
        load_map(path)
    assert "\n" not in str(err.value)


POST = {"type": "Point", "coordinates": [2, 2]}


@pytest.mark.parametrize("radius, message", [
    ([1], "feature post: radius must be a finite number, got [1]"),
    ("abc", "feature post: radius must be a finite number, got 'abc'"),
    (float("inf"), "feature post: radius must be a finite number, got inf"),
    (True, "feature post: radius must be a finite number, got True"),
    (-1, "feature post: a point feature needs a positive 'radius' (a circle)"),
])
def test_a_bad_point_radius_is_one_line_naming_the_feature(tmp_path, radius, message):
    path = _geojson(tmp_path, [HALL, ("obstacle", "post", POST, {"radius": radius})])
    with pytest.raises(MapError) as err:
        load_map(path)
    assert str(err.value) == f"{path}: {message}"


def test_a_huge_radius_in_the_file_is_not_finite(tmp_path):
    path = _geojson(tmp_path, [HALL, ("obstacle", "post", POST, {"radius": 1})])
    path.write_text(path.read_text().replace('"radius": 1', '"radius": 1e400'))
    with pytest.raises(MapError, match=r"^.*: feature post: radius must be a finite number, "
                                       r"got inf$"):
        load_map(path)


@pytest.mark.parametrize("properties", ["x", 3, [1]])
def test_properties_that_are_no_object_are_one_line_naming_the_feature(tmp_path, properties):
    path = _geojson(tmp_path, [HALL])
    data = json.loads(path.read_text())
    data["features"].append({"type": "Feature", "properties": properties, "geometry": POST})
    path.write_text(json.dumps(data))
    with pytest.raises(MapError) as err:
        load_map(path)
    assert str(err.value) == (f"{path}: feature 1: properties must be a JSON object, got "
                              f"{properties!r}")


def test_a_workspace_with_holes_has_them_as_obstacles(tmp_path, car):
    """GeoJSON and WKT: each hole of the workspace polygon is an obstacle, so the free set is
    the polygon with holes (shapely's area) and no sampled start or goal lies in a hole; holes
    that cross the outline or each other are one-line errors."""
    hall = [[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]]
    holes = [[[2, 2], [4, 2], [3, 4], [2, 2]], [[6, 6], [8, 6], [8, 8], [6, 8], [6, 6]]]
    geojson = _geojson(tmp_path, [("workspace", "hall", {"type": "Polygon",
                                                         "coordinates": [hall, *holes]}, {})])
    wkt = tmp_path / "world.wkt"
    wkt.write_text(f"workspace: {shapely.Polygon(hall, holes).wkt}\n")
    truth = shapely.Polygon(hall, holes)
    for path in (geojson, wkt):
        world = load_map(path)
        assert world.workspace.outline is None  # the rectangle's outline is the plain box
        assert len(world.obstacles) == 2
        assert abs(free_area(world) - truth.area) < 1e-9
    config = parse_config({"system": {"name": "dubins", "betas": [0.05]}, "problems": {
        "map": str(geojson), "n_obstacles": 0, "goal_radius": 0.5, "min_goal_distance": 3.0}})
    distribution = build.problem_distribution(config.problems)
    rng = np.random.default_rng(HIDDEN)
    for _ in range(50):
        problem = distribution.sample(rng, car.initial_state)
        assert truth.contains(shapely.Point(problem.start))
        assert truth.contains(shapely.Point(problem.goal.center))
    crossing = [[[8, 8], [12, 8], [12, 9], [8, 8]]]
    path = _geojson(tmp_path, [("workspace", "hall", {"type": "Polygon",
                                                      "coordinates": [hall, *crossing]}, {})])
    with pytest.raises(MapError, match="hall: not a valid polygon with holes") as err:
        load_map(path)
    assert "\n" not in str(err.value)


def test_wkt_map_and_config_errors(tmp_path):
    path = tmp_path / "world.wkt"
    path.write_text("# a room\nworkspace: POLYGON ((0 0, 10 0, 10 10, 0 10, 0 0))\n"
                    "obstacle: POLYGON ((2 2, 4 2, 3 5, 2 2))\n")
    world = load_map(path)
    assert world.workspace.outline is None  # a rectangle is the plain box
    assert isinstance(world.obstacles[0], Polygon)
    config = tmp_path / "config.yaml"
    config.write_text("system: {name: dubins, betas: [0.05]}\nproblems:\n  map: world.wkt\n"
                      "  n_obstacles: 0\n  goal_radius: 1.0\n  min_goal_distance: 5.0\n")
    cfg = load_config(config)  # relative to the config's folder
    assert cfg.problems.world().obstacles == world.obstacles
    config.write_text("system: {name: dubins, betas: [0.05]}\nproblems: {map: nowhere.wkt}\n")
    with pytest.raises(ConfigError, match=r"problems\.map: .*cannot read the map"):
        load_config(config)


def test_inline_obstacles_and_random_polygons(car):
    cfg = parse_config({"system": {"name": "dubins", "betas": [0.05]}, "problems": {
        "n_obstacles": 1, "n_polygons": 2, "polygon_vertices": [5, 7],
        "obstacles": [{"polygon": [[10, 10], [14, 10], [12, 13]]}, {"circle": [5, 20, 1]}]}})
    problem = build.problem_distribution(cfg.problems).sample(np.random.default_rng(0),
                                                              car.initial_state)
    kinds = [type(o).__name__ for o in problem.obstacles]
    assert kinds == ["Polygon", "Circle", "Circle", "Polygon", "Polygon"]
    assert all(5 <= len(o.vertices) <= 7 for o in problem.obstacles[3:])
    assert all(shapely.Polygon(o.vertices).is_valid for o in problem.obstacles[3:])
    with pytest.raises(ConfigError, match=r"problems.obstacles.0: .*exactly one"):
        parse_config({"system": {"name": "dubins", "betas": [0.05]},
                      "problems": {"obstacles": [{}]}})
    with pytest.raises(ConfigError, match=r"problems.obstacles\[0\]: the obstacle is not inside"):
        parse_config({"system": {"name": "dubins", "betas": [0.05]},
                      "problems": {"obstacles": [{"circle": [-5, 0, 1]}]}})


def test_circle_world_config_dumps_as_before():
    cfg = parse_config({"system": {"name": "dubins", "betas": [0.05]}})
    assert set(cfg.problems.model_dump(mode="json")) == {
        "workspace", "n_obstacles", "obstacle_radius", "goal_radius", "min_goal_distance",
        "horizon"}


def test_picture_draws_polygons_and_their_tightened_sets():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.patches import Polygon as PolygonPatch

    from cct_drake import viz

    problem = _polygon_problem(Polygon(((18, 7), (23, 7), (23, 13), (18, 13))))
    fig = viz.plot_problem(problem.tightened(0.5))
    patches = [p for p in fig.axes[0].patches if isinstance(p, PolygonPatch)]
    # wall, its inflated outline, the workspace outline and its erosion, the goal and its erosion
    assert len(patches) == 6
    labels = {p.get_label() for p in patches}
    assert {"polygon obstacle", "workspace", "goal", "tightened goal"} <= labels


@pytest.mark.parametrize("tube", [(0.0, 0.0, 0.0, 0.0), (0.1, 0.05, 0.3, 0.1)],
                         ids=["ball", "sloped-capsule"])
def test_trajopt_polygon_constraint_jacobian_matches_finite_differences(tube, car):
    from cct_drake.planners._transcription import SegmentGroupConstraint
    from cct_drake.tube import Tube

    problem = _polygon_problem(Polygon(((18, 7), (23, 7), (23, 13), (18, 13)))).tightened(
        Tube(*tube))
    con = SegmentGroupConstraint(car, problem, 2, 5, 10, 1e-3, np.arange(problem.n_shapes))
    z = np.random.default_rng(0).uniform(2.0, 20.0, con.n_vars)
    values, jac = con.evaluate(z)
    step = 1e-6
    numeric = np.stack([(con.evaluate(z + step * e)[0] - values) / step
                        for e in np.eye(con.n_vars)], axis=1)
    # the least distance to a polygon has kinks where two features tie: allow a few rows
    rows_ok = np.all(np.abs(jac - numeric) < 1e-4, axis=1)
    assert rows_ok.mean() > 0.97


@pytest.mark.slow
def test_cli_solve_on_a_map_writes_polygons_and_a_picture(tmp_path):
    from typer.testing import CliRunner

    from cct_drake.cli import app

    config = tmp_path / "map.yaml"
    config.write_text(
        "system: {name: dubins, betas: [0.05]}\n"
        f"problems: {{map: {Path(MAPS['corridor']).resolve()}, n_obstacles: 0,"
        " goal_radius: 2.5, min_goal_distance: 12.0, horizon: 600}\n"
        "planner: {name: rrt, max_iterations: 5000}\n"
        "calibration: {n_problems: 12, plans_per_problem: 2}\n")
    out_json, out_png = tmp_path / "solve.json", tmp_path / "solve.png"
    result = CliRunner().invoke(app, ["solve", str(config), "--problem", "1", "--alpha", "0.5",
                                      "--json", str(out_json), "--plot", str(out_png),
                                      "--workers", "1"])
    assert result.exit_code == 0, result.output
    doc = json.loads(out_json.read_text())
    assert len(doc["problem"]["polygons"]) == 3 and len(doc["problem"]["workspace_polygon"]) == 6
    problem = PlanningProblem.from_dict(doc["problem"])
    if doc["certified"]:
        radii = np.full(len(doc["nominal_states"]), doc["q"])
        assert _balls_pass_shapely(problem, np.array(doc["nominal_states"]), radii)
    assert out_png.stat().st_size > 10_000


def test_an_edited_map_at_the_same_path_is_another_identity(tmp_path):
    """A map is named by its path; calibrations and stores are bound to its bytes."""
    from cct_drake.workflows.batch.store import config_hash

    path = tmp_path / "world.wkt"
    path.write_text("workspace: POLYGON ((0 0, 10 0, 10 10, 0 10, 0 0))\n"
                    "obstacle: POLYGON ((2 2, 4 2, 3 5, 2 2))\n")
    config = tmp_path / "config.yaml"
    config.write_text("system: {name: dubins, betas: [0.05]}\nproblems:\n  map: world.wkt\n"
                      "  n_obstacles: 0\n  goal_radius: 1.0\n  min_goal_distance: 5.0\n")
    before = load_config(config)
    identity, key = build.problems_identity(before.problems), config_hash(before)
    assert identity["map_sha256"] and identity["map"] == "world.wkt"
    path.write_text(path.read_text().replace("3 5", "3 6"))  # the same path, another world
    after = load_config(config)
    assert after.problems.model_dump() == before.problems.model_dump()  # the dump cannot tell
    assert build.problems_identity(after.problems)["map_sha256"] != identity["map_sha256"]
    assert config_hash(after) != key
    circles = load_config("experiments/configs/dubins_quick.yaml").problems
    assert build.problems_identity(circles) == circles.model_dump(mode="json")


def test_a_map_runs_record_replays_from_its_run_directory(tmp_path):
    """A run directory's ``config.yaml`` names its map by a path from the run directory, so it
    loads from there and is the same run (same problems identity and store hash) as the
    config it was made from, whose map path was relative to another folder."""
    from cct_drake.workflows.batch.run_directory import RunDirectory
    from cct_drake.workflows.batch.store import config_hash

    original = load_config("experiments/configs/map_corridor.yaml")
    run = tmp_path / "deep" / "run"
    run.mkdir(parents=True)
    RunDirectory(run, original, "experiment").write_record({}, {"command": "experiment"})
    replayed = load_config(run / "config.yaml")
    assert replayed.problems.map != original.problems.map  # another path ...
    assert Path(replayed.problems.map_file()).resolve() == Path(
        original.problems.map_file()).resolve()
    assert build.problems_identity(replayed.problems) == build.problems_identity(
        original.problems)  # ... to the same map: the same identity and the same stored run
    assert config_hash(replayed) == config_hash(original)
