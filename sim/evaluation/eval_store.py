"""Where an evaluation keeps its results, crash-safe.

Layout of the output folder:
- `eval.json`              the settings (scenes, seeds, planners, sways, fruits) and provenance;
- `episodes/<key>.json`    one finished episode each, written to a temporary file, fsync'ed and
                           renamed: a kill at any moment leaves either the whole file or none;
- `results.csv`, `results.parquet`  one row per episode (spec columns, then flattened metrics),
                           rewritten atomically (the CSV at most every few seconds while running).
`--resume` reloads `episodes/` and runs only the missing keys; the settings must match.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from picksim.robots.arm_description import DEFAULT_ROBOT
from picksim.sim.errors import InputError
from picksim.sim.outputs import atomic_write

SPEC_COLUMNS = (
    "scene",
    "seed",
    "planner",
    "robot",
    "sway",
    "fruits",
    "record",
    "log_rate_hz",
    "status",
    "error",
    "recording",
)
"""The episode's settings and outcome; the flattened metrics (versions, host, git revision
included) follow."""
LIST_KEYS = ("fruit", "bodies_touched")
"""Metrics that are lists: stored as JSON text in one column."""


def flatten(prefix: str, value, out: dict) -> None:
    """Nested dicts become dotted columns (`planning_time_s.arm`); lists become JSON text."""
    if isinstance(value, dict):
        for k, v in value.items():
            flatten(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(value, list | tuple):
        out[prefix] = json.dumps(value, sort_keys=True)
    else:
        out[prefix] = value


def result_row(result: dict) -> dict:
    """One table row from a `run_episode` result: the spec's columns, then the metrics."""
    spec = result["spec"]
    row = {
        "scene": spec["scene"],
        "seed": spec["seed"],
        "planner": spec["planner"],
        "robot": spec.get("robot", DEFAULT_ROBOT),
        "sway": spec["sway"],
        "fruits": spec["fruits"],
        "record": spec["record"],
        "log_rate_hz": spec["log_rate_hz"],
        "status": result["status"],
        "error": result.get("error", ""),
        "recording": result.get("recording") or "",
    }
    metrics = dict(result.get("metrics", {}))
    if "scene" in metrics:
        row["scene_name"] = metrics.pop("scene")  # the generated scene's name, e.g. orchard-3
    metrics.pop("seed", None)
    metrics.pop("planner", None)
    metrics.pop("robot", None)
    flatten("", metrics, row)
    return row


def columns(rows: list[dict]) -> list[str]:
    """Spec columns first, then every other key in sorted order (a stable header)."""
    rest = sorted({k for r in rows for k in r} - set(SPEC_COLUMNS))
    return list(SPEC_COLUMNS) + rest


def sort_key(row: dict) -> tuple:
    return (row["scene"], row["planner"], row["sway"], row["seed"])


class ResultStore:
    """The results of one evaluation folder (see the module docstring)."""

    def __init__(self, out_dir: Path) -> None:
        self.out = Path(out_dir)
        self.episodes = self.out / "episodes"

    def open(self, settings: dict, resume: bool) -> dict[str, dict]:
        """Create or reopen the folder; return the finished results by key.

        A folder that already holds results needs `resume`; resuming needs the same settings."""
        manifest = self.out / "eval.json"
        try:
            self.episodes.mkdir(parents=True, exist_ok=True)
            probe = self.out / ".write-probe"
            probe.write_bytes(b"")
            probe.unlink()
        except OSError as exc:
            raise InputError(f"cannot write to output folder {self.out}: {exc.strerror}") from exc
        done = self.load()
        if (done or manifest.exists()) and not resume:
            raise InputError(
                f"{self.out} holds an earlier evaluation: pass --resume or choose another --out"
            )
        if manifest.exists():
            old = json.loads(manifest.read_text()).get("settings", {})
            if old != settings["settings"]:
                raise InputError(
                    f"--resume with other settings than {manifest}: "
                    f"{_diff(old, settings['settings'])}"
                )
        else:
            atomic_write(manifest, _json_bytes(settings))
        return done

    def load(self) -> dict[str, dict]:
        """Every finished episode in the folder (partial files of a killed run are ignored)."""
        done = {}
        for f in sorted(self.episodes.glob("*.json")):
            try:
                result = json.loads(f.read_text())
            except (OSError, json.JSONDecodeError):
                continue
            done[result["key"]] = result
        return done

    def add(self, result: dict) -> None:
        atomic_write(self.episodes / f"{result['key']}.json", _json_bytes(result))

    def write_csv(self, rows: list[dict]) -> None:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=columns(rows), lineterminator="\n")
        writer.writeheader()
        for r in rows:
            writer.writerow({k: "" if v is None else v for k, v in r.items()})
        atomic_write(self.out / "results.csv", buf.getvalue().encode())

    def write_parquet(self, rows: list[dict]) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        cols = columns(rows)
        table = pa.table({c: _arrow_column([r.get(c) for r in rows], pa) for c in cols})
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink)
        atomic_write(self.out / "results.parquet", sink.getvalue().to_pybytes())


def _arrow_column(values: list, pa):
    """A typed column: bool, int64, float64 (ints mixed with floats) or string; None is null."""
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return pa.array(values, pa.bool_())
    if present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return pa.array(values, pa.int64())
    if present and all(isinstance(v, int | float) and not isinstance(v, bool) for v in present):
        return pa.array([None if v is None else float(v) for v in values], pa.float64())
    return pa.array([None if v is None else str(v) for v in values], pa.string())


def _json_bytes(payload: dict) -> bytes:
    return (json.dumps(payload, indent=1, sort_keys=True, allow_nan=False) + "\n").encode()


def _diff(old: dict, new: dict) -> str:
    keys = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
    return "; ".join(f"{k} was {old.get(k)!r}, now {new.get(k)!r}" for k in keys)
