"""One import package: `picksim`, whose subpackages are the repository's top-level folders."""

import subprocess
import sys
import tomllib

from tests.paths import ROOT

TOPS = ("robots", "scenes", "planner", "sim")


def _setuptools() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def test_every_folder_with_an_init_is_a_listed_subpackage():
    """The package list is explicit (package-dir maps names to folders): a new folder that is
    not listed would be missing from the wheel."""
    listed = set(_setuptools()["packages"])
    found = {"picksim"} | {
        "picksim." + ".".join(init.parent.relative_to(ROOT).parts)
        for top in TOPS
        for init in (ROOT / top).rglob("__init__.py")
    }
    assert listed == found
    dirs = _setuptools()["package-dir"]
    assert dirs == {"picksim": "picksim", **{f"picksim.{t}": t for t in TOPS}}


def test_outside_the_checkout_picksim_imports_and_the_folder_names_do_not(tmp_path):
    code = (
        "import importlib.util, picksim, picksim.sim.cli.main, picksim.planner.arm.problem\n"
        "print(all(importlib.util.find_spec(n) is None for n in "
        "('sim', 'planner', 'robots', 'scenes')))"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                          text=True, env={"PATH": "/usr/bin:/bin"})  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "True"
