"""The arrows of the house, read from every module's imports (ast, so strings and comments do
not count): one way between the four packages and between the subpackages inside them."""

import ast

import pytest

from tests.paths import ROOT

TOPS = ("scenes", "robots", "planner", "sim")
MAY_IMPORT = {
    # package or subpackage -> what it may import besides itself (picksim.* names, shortened)
    "scenes": set(),
    "robots": {"scenes"},
    "planner.budget": set(),
    "planner.collision": {"scenes", "robots"},
    "planner.grid": {"scenes", "robots", "planner.budget"},
    "planner.formats": {"scenes", "robots"},
    "planner.arm": {"scenes", "robots", "planner.budget", "planner.collision"},
    "planner.smoothing": {"scenes", "robots", "planner.budget", "planner.collision", "planner.arm"},
    "planner.registry": {
        "planner.budget",
        "planner.collision",
        "planner.arm",
        "planner.smoothing",
        "planner.plugins",
    },
    "planner.plugins": set(),  # entry points of other distributions: nothing of ours
    "planner.terrain": {
        "scenes",
        "planner.budget",
        "planner.grid",
        "planner.arm",
        "planner.smoothing",
    },  # fmt: skip
    "planner.pick": {"scenes", "robots", "planner"},
    "sim.top": {"scenes", "robots", "planner"},
    "sim.recording": {"scenes", "robots", "planner", "sim.top"},
    "sim.episode": {"scenes", "robots", "planner", "sim.top", "sim.recording"},
    "sim.render": {"scenes", "robots", "sim.top"},
    "sim.evaluation": {
        "scenes",
        "robots",
        "planner",
        "sim.top",
        "sim.recording",
        "sim.episode",
        "sim.render",
    },
    "sim.cli": {"scenes", "robots", "planner", "sim"},
}
SIM_TOP = {"world", "errors", "provenance", "scene_source", "robot_source", "outputs"}


def unit(dotted: str) -> str:
    """'planner.arm.problem' -> 'planner.arm'; 'sim.world' -> 'sim.top'; 'scenes.io' -> 'scenes'."""
    parts = dotted.split(".")
    if parts[0] in ("scenes", "robots") or len(parts) == 1:
        return parts[0]
    if parts[0] == "sim" and parts[1] in SIM_TOP | {"__init__"}:
        return "sim.top"
    return ".".join(parts[:2])


def allowed(src: str, dst: str) -> bool:
    if dst == src or dst.startswith(src + "."):
        return True
    return any(dst == a or dst.startswith(a + ".") for a in MAY_IMPORT[src])


def edges():
    for top in TOPS:
        for path in (ROOT / top).rglob("*.py"):
            module = ".".join(path.relative_to(ROOT).with_suffix("").parts)
            for node in ast.walk(ast.parse(path.read_text())):
                names = []
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                    # `from picksim.sim import provenance` imports picksim.sim.provenance
                    names = [f"{node.module}.{a.name}" for a in node.names]
                for name in names:
                    yield module, name


def test_every_import_follows_the_arrows():
    bad = []
    for module, name in edges():
        if name.split(".")[0] in TOPS:
            bad.append(f"{module} imports {name} (not through picksim.)")
            continue
        if not name.startswith("picksim."):
            continue
        dst = name.removeprefix("picksim.")
        if dst.split(".")[0] not in TOPS:
            continue
        src = unit(module)
        if not allowed(src, unit(dst)):
            bad.append(f"{module} ({src}) imports {name}")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("lib", ["mujoco", "rerun"])
def test_planner_never_imports_the_simulator_or_the_recorder(lib):
    assert not [m for m, n in edges() if m.startswith("planner") and n.split(".")[0] == lib]


def test_the_rules_forbid_the_arrows_backwards():
    assert not allowed("planner.grid", "planner.arm")  # grid search never imports arm planning
    assert not allowed("planner.arm", "planner.smoothing")
    assert not allowed("sim.episode", "sim.evaluation") and not allowed("planner.arm", "sim.top")
    assert allowed("sim.cli", "sim.episode") and allowed("planner.pick", "planner.arm")
    assert unit("sim.world") == "sim.top" and unit("planner.arm.problem.Budget") == "planner.arm"
