"""Read a picksim `.rrd` back (Rerun's `RrdReader`): entities, their times and components."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun.chunk as rrc

from picksim.sim.recording.recording import TIMELINE


@dataclass
class EntityData:
    static: dict[str, list] = field(default_factory=dict)
    """component name (e.g. 'Boxes3D:half_sizes') -> values logged statically."""
    times: list[float] = field(default_factory=list)
    """`sim_time` of each temporal row, seconds."""
    temporal: dict[str, list] = field(default_factory=lambda: defaultdict(list))
    """component name -> one value per temporal row (aligned with `times` per chunk)."""


class Recording:
    """All chunks of the first recording store in an `.rrd`, grouped by entity path."""

    def __init__(self, path: str | Path) -> None:
        reader = rrc.RrdReader(Path(path))
        self.entities: dict[str, EntityData] = defaultdict(EntityData)
        for chunk in reader.stream():
            self._add(chunk)

    def _add(self, chunk: rrc.Chunk) -> None:
        entity = self.entities[chunk.entity_path]
        batch: pa.RecordBatch = chunk.to_record_batch()
        components = [name for name in batch.schema.names if name != TIMELINE and ":" in name]
        if chunk.is_static:
            for name in components:
                entity.static[name] = batch.column(name).to_pylist()
            return
        if TIMELINE not in batch.schema.names:
            return
        nanos = batch.column(TIMELINE).cast(pa.int64()).to_numpy()
        entity.times.extend((nanos / 1e9).tolist())
        for name in components:
            entity.temporal[name].extend(batch.column(name).to_pylist())

    def paths(self, prefix: str = "") -> list[str]:
        """Entity paths (with a leading '/') that start with `prefix`."""
        prefix = prefix if prefix.startswith("/") or not prefix else "/" + prefix
        return sorted(p for p in self.entities if p.startswith(prefix))

    def times(self, path: str) -> np.ndarray:
        return np.asarray(self.entities[_norm(path)].times)

    def values(self, path: str, component: str) -> list:
        return self.entities[_norm(path)].temporal.get(component, [])

    def static(self, path: str, component: str) -> list | None:
        return self.entities[_norm(path)].static.get(component)

    def texts(self, path: str = "/events") -> list[str]:
        return [row[0] for row in self.values(path, "TextLog:text") if row]


def _norm(path: str) -> str:
    return path if path.startswith("/") else "/" + path
