"""The planning collision model: spheres per link in the link frame, per robot.

The built-in robots' spheres are shipped in robots/data (made by `python -m
picksim.robots.fit_spheres`; see its docstring for the method and `SphereModel.fit_report` for
how tight and how conservative each link's fit is). Any other arm (a robot file) is fitted on
first use and cached under `$PICKSIM_CACHE` (default `~/.cache/picksim`), keyed by the digest
of the fit's inputs: the same inputs as a built-in arm give that arm's shipped file.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from picksim.robots.arm_description import DEFAULT_ROBOT, ArmDescription, builtin_arm

DATA_FILE = "spheres.json"
"""The UR5's (the default robot's) shipped file."""


@dataclass(frozen=True)
class SphereModel:
    """Spheres per link; arrays are read-only.

    `centers[link]` is (n, 3) in the link's frame (metres), `radii[link]` is (n,).
    """

    links: tuple[str, ...]
    centers: dict[str, np.ndarray]
    radii: dict[str, np.ndarray]
    input_digest: str
    fit_report: dict[str, Any]

    def stacked(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """All spheres at once: link index into `links` (N,), centres (N, 3), radii (N,)."""
        index = np.concatenate([np.full(len(self.radii[k]), i) for i, k in enumerate(self.links)])
        centers = np.concatenate([self.centers[k] for k in self.links])
        radii = np.concatenate([self.radii[k] for k in self.links])
        return index, centers, radii


def cache_dir() -> Path:
    """Where fitted sphere models of robot files are kept."""
    return Path(os.environ.get("PICKSIM_CACHE", Path.home() / ".cache" / "picksim")) / "spheres"


def load_sphere_model(arm: ArmDescription | None = None) -> SphereModel:
    """The sphere model of `arm` (default: the UR5): shipped, cached, or fitted now."""
    from picksim.robots.fit_spheres import input_digest

    arm = arm or builtin_arm(DEFAULT_ROBOT)
    digest = input_digest(arm)
    shipped = _shipped().get(digest)
    if shipped is not None:
        return _model_from(shipped)
    path = cache_dir() / f"{digest}.json"
    if not path.is_file():
        _fit_into(arm, path)
    return _model_from(path.read_text())


@cache
def _shipped() -> dict[str, str]:
    """Digest -> text of every shipped sphere file."""
    out = {}
    for entry in resources.files("picksim.robots.data").iterdir():
        if entry.name.startswith("spheres") and entry.name.endswith(".json"):
            text = entry.read_text()
            out[json.loads(text)["input_digest"]] = text
    return out


def _fit_into(arm: ArmDescription, path: Path) -> None:
    from picksim.robots.fit_spheres import fit_model

    sys.stderr.write(
        f"picksim: fitting the planning spheres of robot {arm.name!r} (first use; about a "
        f"minute), cached in {path.parent}\n"
    )
    doc = fit_model(arm)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    with os.fdopen(fd, "w") as f:
        f.write(json.dumps(doc, indent=1) + "\n")
    os.replace(tmp, path)


@cache
def _model_from(text: str) -> SphereModel:
    doc = json.loads(text)
    links = tuple(doc["links"])
    return SphereModel(
        links=links,
        centers={k: _frozen(doc["links"][k]["centers"], (-1, 3)) for k in links},
        radii={k: _frozen(doc["links"][k]["radii"], (-1,)) for k in links},
        input_digest=doc["input_digest"],
        fit_report=doc["fit_report"],
    )


def _frozen(values: list, shape: tuple[int, ...]) -> np.ndarray:
    array = np.asarray(values, dtype=np.float64).reshape(shape)
    array.setflags(write=False)
    return array
