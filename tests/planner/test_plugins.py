"""Planner plugins (entry-point group picksim.planners): found, lazy, built, and every failure
reported in one line while the built-ins keep working."""

import sys

import numpy as np
import pytest

from picksim.planner import plugins
from picksim.planner.arm.path import path_valid
from picksim.planner.arm.problem import PlanProblem, Status
from picksim.planner.registry import PLANNERS, catalog, make_planner, planner_error, planner_names
from tests.planner.box_world import wall_world
from tests.planner.plugin_dist import BROKEN_ENTRY_POINTS, write_dist, write_example_dist

MODULES = ("pt_example_planner", "pt_clash", "pt_raises_on_import", "pt_bad_factories", "pt_second")


@pytest.fixture(autouse=True)
def fresh_registry():
    """Each test sees exactly the distributions on its sys.path, and imports plugins anew."""
    plugins.clear_cache()
    yield
    plugins.clear_cache()
    for m in MODULES:
        sys.modules.pop(m, None)


@pytest.fixture
def site(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(write_example_dist(tmp_path / "site")))
    return tmp_path / "site"


def by_name(name: str, origin: str = "pt-plugins 0.1"):
    return next(i for i in catalog() if i.name == name and i.origin == origin)


def test_a_plugin_is_named_built_and_solves(site):
    assert "pt-example" in planner_names() and planner_names()[: len(PLANNERS)] == list(PLANNERS)
    planner = make_planner("pt-example", step=0.3)
    assert planner.options.step == 0.3
    world = wall_world()
    result = planner.plan(PlanProblem(world, [-0.5, 0.0], [0.5, 0.0], seed=1))
    assert result.status is Status.SOLVED and path_valid(world, result.waypoints, 0.005)
    assert np.array_equal(result.waypoints[[0, -1]], [[-0.5, 0.0], [0.5, 0.0]])
    info = by_name("pt-example")
    assert info.status == "ok" and info.description.startswith("Straight line if valid")
    assert planner_error("pt-example") == ""
    with pytest.raises(ValueError, match="'pt-example' .* failed: .*TypeError.*stepp"):
        make_planner("pt-example", stepp=0.3)


def test_nothing_is_imported_until_listed_or_used(site):
    assert {"pt-example", "pt-missing", "pt-raises"} <= set(planner_names())
    make_planner("astar")
    assert not [m for m in MODULES if m in sys.modules]
    make_planner("pt-example")
    assert "pt_example_planner" in sys.modules and "pt_bad_factories" not in sys.modules
    catalog()
    assert "pt_bad_factories" in sys.modules


def test_a_built_in_name_stays_the_built_in_and_the_plugin_is_reported(site):
    assert make_planner("astar").name == "astar"  # the lattice A*, not the example planner
    assert planner_names().count("astar") == 1
    clash = by_name("astar")
    assert clash.status == "shadowed" and "built-in" in clash.reason
    assert "pt_clash" not in sys.modules  # a shadowed plugin is never imported


def test_of_two_plugins_with_one_name_the_first_on_sys_path_wins(site, tmp_path, monkeypatch):
    entry, module = {"pt-example": "pt_second:make"}, {"pt_second": "make = None\n"}
    second = write_dist(tmp_path / "second", "pt-second", "2.0", entry, module)
    monkeypatch.setattr(sys, "path", [*sys.path, str(second)])  # after `site`
    plugins.clear_cache()
    assert make_planner("pt-example").name == "example-rrt"
    loser = by_name("pt-example", "pt-second 2.0")
    assert loser.status == "shadowed" and "pt-plugins 0.1" in loser.reason


@pytest.mark.parametrize(
    "name, why",
    [
        ("pt-missing", "cannot import pt_not_there:make: ModuleNotFoundError"),
        ("pt-import-error", "ImportError: needs libfoo, which is not installed"),
        ("pt-raises", "pt_bad_factories:raises() failed: RuntimeError: no licence server"),
        ("pt-not-planner", "not_a_planner() returned int, not a Planner"),
    ],
)
def test_a_broken_plugin_is_listed_and_refused_in_one_line(site, name, why):
    info = by_name(name)
    assert info.status == "broken" and why in info.reason and "\n" not in info.reason
    with pytest.raises(ValueError) as exc:
        make_planner(name)
    message = str(exc.value)
    assert f"planner {name!r} (plugin of pt-plugins 0.1) is broken" in message and why in message
    assert "\n" not in message and planner_error(name) == message
    assert set(BROKEN_ENTRY_POINTS) <= set(planner_names())  # named, so refused by reason
    for built_in in PLANNERS:  # the built-ins do not care
        assert planner_error(built_in) == "" and make_planner(built_in) is not None


def test_without_plugins_only_the_built_ins(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    assert [n for n in planner_names() if n.startswith("pt-")] == []
    assert "unknown planner 'pt-example'" in planner_error("pt-example")
