"""Write an episode's files all-or-nothing: into a hidden staging folder, then move them in.

A run that fails half way (bad input found late, an exception, Ctrl-C) leaves no partial
`episode.rrd` or `metrics.json` behind.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from picksim.sim.errors import InputError


@contextmanager
def staged_outputs(out_dir: Path) -> Iterator[Path]:
    """Yield a staging folder; on success its files replace those of the same name in out_dir."""
    out_dir = Path(out_dir)
    created = not out_dir.exists()
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=".staging-", dir=out_dir))
    except OSError as exc:
        raise InputError(f"cannot write to output folder {out_dir}: {exc.strerror}") from exc
    ok = False
    try:
        yield stage
        for f in sorted(stage.iterdir()):
            os.replace(f, out_dir / f.name)
        ok = True
    finally:
        shutil.rmtree(stage, ignore_errors=True)
        if not ok and created:
            shutil.rmtree(out_dir, ignore_errors=True)


def write_json(path: Path, payload: dict) -> None:
    """JSON with sorted keys and a trailing newline (stable diffs between runs)."""
    path.write_text(json.dumps(payload, indent=2, sort_keys=True, allow_nan=False) + "\n")
