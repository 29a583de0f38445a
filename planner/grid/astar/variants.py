"""The A* variants by name: what each one is, and what it promises about path cost.

| name | f | promise |
|---|---|---|
| classic | g + h_euclid | optimal (the paper's "traditional A*") |
| octile | g + h_tight | optimal; h_tight = octile (8/26-conn.) or Manhattan (4/6-conn.) |
| weighted | w1 g + w2 h_tight | cost <= (w2 / w1) * optimum for w2 >= w1 > 0 |
| angle-cosine | w1 g + w2 (h_euclid + omega (1 - cos theta)) | cost <= w2/w1 (optimum + 2 omega) |
| pruned | g + h_tight, jump-point / table pruning | optimal (the product's "improved A*") |

The angle-cosine term, as the paper describes it (a penalty weighted by omega on nodes whose
direction deviates from start->goal), read literally: cos(theta) = (vs . vn) / (|vs| |vn|) with
vs = goal - start and vn = goal - node, added as omega * (1 - cos(theta)). Why this form: theta
measures how far the node has strayed from the start-goal line as seen from the goal; 1 - cos is
0 on that line and at the goal (so h(goal) stays 0) and at most 2 behind it, so the term is in
cells like h and bounded by 2 omega. That makes h inadmissible by at most 2 omega, hence the
additive bound; for the bound to hold this variant reopens closed nodes whose g improves (the
others never do: classic, octile and pruned have consistent h; weighted A* keeps its bound
without reopening, Likhachev et al. 2003). Measured here it does not cut visited nodes the way
the paper reports (scripts/paper_table6.py); the product's improved A* is `pruned`.
Parameters by name: "weighted:w2=2", "angle-cosine:omega=12".
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass


@dataclass(frozen=True)
class Variant:
    """One way of running the engine; `bound(optimum)` is the worst cost it may return."""

    name: str
    heuristic: str  # "euclidean" or "tight"
    w1: float = 1.0
    w2: float = 1.0
    omega: float = 0.0
    pruned: bool = False

    @property
    def reopen(self) -> bool:
        """Only an inconsistent (angle) term needs closed nodes reopened to keep its bound."""
        return self.omega > 0.0

    @property
    def optimal(self) -> bool:
        return self.w1 == self.w2 and self.omega == 0.0

    def bound(self, optimum: float) -> float:
        """The documented upper bound on the returned cost, given the optimal cost."""
        return self.w2 / self.w1 * (optimum + 2.0 * self.omega)

    @property
    def label(self) -> str:
        """The name with any parameter that differs from the registered default."""
        base = VARIANTS.get(self.name, self)
        diffs = [
            f"{k}={getattr(self, k):g}"
            for k in ("w1", "w2", "omega")
            if getattr(self, k) != getattr(base, k)
        ]
        return self.name + (":" + ",".join(diffs) if diffs else "")


VARIANTS: dict[str, Variant] = {
    v.name: v
    for v in (
        Variant("classic", "euclidean"),
        Variant("octile", "tight"),
        Variant("weighted", "tight", w2=1.5),
        Variant("angle-cosine", "euclidean", omega=5.0),
        Variant("pruned", "tight", pruned=True),
    )
}
"""The registry: every name the planners, the CLI and the benchmarks may use."""


@functools.cache
def get_variant(spec: str) -> Variant:
    """A variant from "name" or "name:key=value,..." (keys: w1, w2, omega)."""
    name, _, params = spec.partition(":")
    if name not in VARIANTS:
        raise ValueError(f"unknown variant {name!r} (known: {', '.join(VARIANTS)})")
    changes: dict[str, float] = {}
    if params and VARIANTS[name].pruned:
        raise ValueError(f"variant {name!r} takes no parameters")
    for item in filter(None, params.split(",")):
        key, _, value = item.partition("=")
        if key not in ("w1", "w2", "omega"):
            raise ValueError(f"variant {name!r} has no parameter {key!r} (w1, w2, omega)")
        try:
            changes[key] = float(value)
        except ValueError:
            raise ValueError(f"variant parameter {key} needs a number, got {value!r}") from None
    variant = dataclasses.replace(VARIANTS[name], **changes)
    if not (variant.w1 > 0 and variant.w2 >= variant.w1 and variant.omega >= 0):
        raise ValueError(f"variant {spec!r} needs w2 >= w1 > 0 and omega >= 0")
    return variant
