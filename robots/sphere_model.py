"""The planning collision model: spheres per link in the link frame, loaded from robots/data.

The data is made by `python -m robots.fit_spheres` (see its docstring for the method and
`SphereModel.fit_report` for how tight and how conservative each link's fit is).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any

import numpy as np

DATA_FILE = "spheres.json"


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


@cache
def load_sphere_model() -> SphereModel:
    """Read `robots/data/spheres.json` (cached: the model is immutable)."""
    doc = json.loads(resources.files("picksim.robots.data").joinpath(DATA_FILE).read_text())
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
