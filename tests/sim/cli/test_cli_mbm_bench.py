"""`mbm-bench`: CSV rows and columns, the summary table, and one-line errors for bad input."""

import argparse
import csv
import importlib.util
import json
from pathlib import Path

import pytest

from picksim.sim.cli import cli_mbm_bench
from picksim.sim.errors import InputError
from tests.paths import MBM

pytestmark = pytest.mark.skipif(not MBM.is_dir(), reason="../shared/benchmarks/mbm not present")
PAIR = "fts_robotside:wrist_2_link"


def parse(*extra: str, problems: Path = MBM / "box.json", out: Path = Path("r.csv")):
    parser = argparse.ArgumentParser()
    cli_mbm_bench.register(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(["mbm-bench", "--problems", str(problems), "--urdf",
                              str(MBM / "ur5_spherized.urdf"), "--srdf", str(MBM / "ur5.srdf"),
                              "--out", str(out), *extra])  # fmt: skip


def test_rows_columns_and_summary(tmp_path, capsys):
    names = ["de-astar"] + (["ompl-rrtconnect"] if importlib.util.find_spec("ompl") else [])
    flags = ["--ignore-pair", PAIR, "--limit", "2", "--time-limit", "5"]
    for n in names:
        flags += ["--planner", n]
    args = parse(*flags, out=tmp_path / "out" / "results.csv")
    assert args.func(args) == 0
    with (tmp_path / "out" / "results.csv").open() as f:
        rows = list(csv.DictReader(f))
    required = "scenario,index,planner,valid,solved,time_s,length,recheck_ok".split(",")
    assert set(required) <= set(rows[0]) and set(cli_mbm_bench.COLUMNS) == set(rows[0])
    assert [(r["index"], r["planner"]) for r in rows] == [(i, n) for i in "12" for n in names]
    ours = [r for r in rows if r["planner"] == "de-astar"]
    assert all(r["valid"] == "1" and r["solved"] == "1" for r in ours)
    assert all(r["recheck_ok"] == "1" and r["ends_ok"] == "1" for r in ours)
    assert all(float(r["time_s"]) >= float(r["search_s"]) > 0 for r in ours)
    printed = capsys.readouterr().out
    assert "machine:" in printed and "| box | de-astar | 2/2 |" in printed
    assert "paths failing a 0.005 rad re-check" in printed


def test_invalid_problem_is_a_row_not_counted(tmp_path, capsys):
    raw = json.loads((MBM / "bookshelf_small.json").read_text())
    invalid = set(range(1, 101)) - set(json.loads((MBM / "validity.json").read_text())
                                       ["scenarios"]["bookshelf_small"]["valid"])  # fmt: skip
    raw["problems"] = [p for p in raw["problems"] if p["index"] in invalid][:1]
    path = tmp_path / "one.json"
    path.write_text(json.dumps(raw))
    args = parse("--ignore-pair", PAIR, problems=path, out=tmp_path / "r.csv")
    assert args.func(args) == 0
    (row,) = list(csv.DictReader((tmp_path / "r.csv").open()))
    assert row["valid"] == "0" and row["solved"] == "0" and row["time_s"] == ""
    assert "| bookshelf_small | de-astar | 0/0 |" in capsys.readouterr().out


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--ignore-pair", "nocolon"], "LINK_A:LINK_B"),
        (["--ignore-pair", "ghost:wrist_2_link"], "ghost"),
        (["--planner", "rrt-star"], "unknown planner"),
        (["--limit", "0"], "--limit"),
        (["--time-limit", "-1"], "--time-limit"),
        (["--time-limit", "nan"], "--time-limit"),
    ],
)
def test_bad_input_is_one_line(tmp_path, extra, message):
    args = parse(*extra, out=tmp_path / "r.csv")
    with pytest.raises(InputError, match=message) as err:
        args.func(args)
    assert "\n" not in str(err.value)


def test_missing_or_malformed_files(tmp_path):
    args = parse(problems=tmp_path / "none.json")
    with pytest.raises(InputError, match="no such file"):
        args.func(args)
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    args = parse(problems=bad, out=tmp_path / "r.csv")
    with pytest.raises(InputError, match="cannot read"):
        args.func(args)
