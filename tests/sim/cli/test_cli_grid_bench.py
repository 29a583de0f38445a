"""`picksim grid-bench`: CSV rows, the printed summary, and one-line errors on bad input."""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import pytest

from picksim.sim.cli import cli_grid_bench
from picksim.sim.errors import InputError
from tests.paths import ARENA


def run(*argv: str) -> int:
    parser = argparse.ArgumentParser()
    cli_grid_bench.register(parser.add_subparsers())
    args = parser.parse_args(["grid-bench", *argv])
    return args.func(args)


@pytest.fixture
def tiny(tmp_path: Path) -> tuple[Path, Path]:
    (tmp_path / "t.map").write_text("type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n")
    (tmp_path / "t.map.scen").write_text(
        "version 1\n0\tt.map\t4\t3\t0\t0\t3\t2\t5\n1\tt.map\t4\t3\t0\t1\t3\t1\t5\n"
    )
    return tmp_path / "t.map", tmp_path / "t.map.scen"


def test_rows_and_summary(tiny, tmp_path: Path, capsys) -> None:
    out = tmp_path / "r.csv"
    assert run("--map", str(tiny[0]), "--scen", str(tiny[1]), "--out", str(out),
               "--variant", "pruned", "--variant", "weighted:w2=2") == 0  # fmt: skip
    rows = list(csv.DictReader(out.open()))
    assert [(r["query"], r["variant"]) for r in rows] == [
        ("0", "pruned"), ("1", "pruned"), ("0", "weighted:w2=2"), ("1", "weighted:w2=2")
    ]  # fmt: skip
    assert set(cli_grid_bench.COLUMNS) <= set(rows[0])
    assert float(rows[0]["cost"]) == pytest.approx(5.0)  # no corner may be cut
    assert all(r["status"] == "solved" and float(r["time_ms"]) >= 0 for r in rows)
    text = capsys.readouterr().out
    assert "2 queries" in text and "expanded/classic" in text and "median ms" in text
    line = next(ln for ln in text.splitlines() if ln.startswith("pruned"))
    assert "100.0%" in line


@pytest.mark.skipif(not ARENA.exists(), reason=f"{ARENA} not present")
def test_arena_every_variant(tmp_path: Path, capsys) -> None:
    out = tmp_path / "arena.csv"
    assert run("--map", str(ARENA), "--scen", f"{ARENA}.scen", "--out", str(out)) == 0
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 160 * 5
    summary = {ln.split()[0]: ln.split() for ln in capsys.readouterr().out.splitlines()[2:]}
    for name in ("classic", "octile", "pruned"):
        assert summary[name][1:3] == ["160", "100.0%"]
    assert float(summary["pruned"][3]) < float(summary["octile"][3]) < 1.0


@pytest.mark.parametrize(
    "change, words",
    [
        ({"--variant": "astar"}, "--variant astar: unknown variant"),
        ({"--map": "missing.map"}, "cannot read"),
        ({"--scen": "bad.scen"}, "line 1 should be 'version 1'"),
        ({"--scen": "other.scen"}, "is for a 5x3 map"),
        ({"--out": "no/such/dir/r.csv"}, "cannot write"),
    ],
)
def test_bad_input_is_one_line(tiny, tmp_path: Path, change, words) -> None:
    (tmp_path / "bad.scen").write_text("0\tt.map\t4\t3\t0\t0\t3\t2\t4.4\n")
    (tmp_path / "other.scen").write_text("version 1\n0\tt.map\t5\t3\t0\t0\t3\t2\t4.4\n")
    argv = {"--map": str(tiny[0]), "--scen": str(tiny[1]), "--out": str(tmp_path / "r.csv")}
    argv.update({k: str(tmp_path / v) if k != "--variant" else v for k, v in change.items()})
    with pytest.raises(InputError, match=words) as err:
        run(*[x for kv in argv.items() for x in kv])
    assert "\n" not in str(err.value)
