"""`picksim warm` (what `make install` runs): it runs to the end and says so; afterwards the
kernels it compiled load from numba's cache (a second process does not recompile)."""

import subprocess
import sys


def test_warm_runs_and_reports(capsys):
    from picksim.sim.cli.main import main

    assert main(["warm"]) == 0
    assert "numba kernels compiled and cached" in capsys.readouterr().out


def test_a_fresh_process_finds_the_lattice_kernel_cached():
    code = (
        "import numpy as np; from picksim.planner.arm import lattice_core as c;"
        "c.nearest(np.zeros((2, 6)), 2, np.zeros(6), 1.0, 9.0, 1);"
        "print(len(c.nearest.stats.cache_hits), len(c.nearest.stats.cache_misses))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    hits, misses = map(int, out.stdout.split())
    assert hits >= 1 and misses == 0, out.stdout
