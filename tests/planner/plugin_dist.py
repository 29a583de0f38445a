"""Throwaway planner plugins for tests: a distribution on disk without pip.

A folder on sys.path holding `<name>-<version>.dist-info/` (METADATA, entry_points.txt) is an
installed distribution to importlib.metadata; the modules its entry points name sit beside it.
"""

from __future__ import annotations

from pathlib import Path

from tests.paths import ROOT

EXAMPLE = ROOT / "scripts" / "example_planner.py"

BROKEN_MODULES = {
    "pt_raises_on_import": 'raise ImportError("needs libfoo, which is not installed")\n',
    "pt_bad_factories": (
        '"""Factories that fail in each way a plugin can."""\n\n\n'
        "def raises(**options):\n"
        '    raise RuntimeError("no licence server\\nsecond line")\n\n\n'
        "def not_a_planner(**options):\n"
        "    return 42\n"
    ),
}
BROKEN_ENTRY_POINTS = {
    "pt-missing": "pt_not_there:make",
    "pt-import-error": "pt_raises_on_import:make",
    "pt-raises": "pt_bad_factories:raises",
    "pt-not-planner": "pt_bad_factories:not_a_planner",
}


def write_dist(root: Path, name: str, version: str, entry_points: dict[str, str],
               modules: dict[str, str] | None = None) -> Path:  # fmt: skip
    """Write distribution `name` with `entry_points` (name -> "module:attr") in the group
    picksim.planners, plus `modules` (module name -> source), under `root`; returns `root`."""
    info = root / f"{name.replace('-', '_')}-{version}.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
    lines = "".join(f"{k} = {v}\n" for k, v in entry_points.items())
    (info / "entry_points.txt").write_text(f"[picksim.planners]\n{lines}")
    for module, source in (modules or {}).items():
        (root / f"{module}.py").write_text(source)
    return root


def write_example_dist(root: Path, module: str = "pt_example_planner") -> Path:
    """`pt-plugins 0.1`: scripts/example_planner.py as `pt-example`, the same factory under a
    built-in's name (`astar`, from module pt_clash), and the broken plugins of
    BROKEN_ENTRY_POINTS."""
    entry_points = {"pt-example": f"{module}:make_planner", "astar": "pt_clash:make_planner"}
    clash = f"from {module} import make_planner  # noqa: F401\n"
    modules = {module: EXAMPLE.read_text(), "pt_clash": clash, **BROKEN_MODULES}
    return write_dist(root, "pt-plugins", "0.1", {**entry_points, **BROKEN_ENTRY_POINTS}, modules)
