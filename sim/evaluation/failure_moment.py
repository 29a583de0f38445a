"""The moment a fruit's pick failed, read back from the episode's recording: when it happened
(from the events log) and the robot's joint positions and the fruit poses logged then.

The episode logs `<fruit>: failed at <stage>: <reason>` (or `<fruit>: unreachable: ...` when no
stance was found) when it gives a fruit up. A touch of an obstacle is only judged at the end of
the pick, so for that reason the time is the first contact's, which the episode logs as
`<fruit>: first contact at <t> s: ...`. Joint positions come from `plots/joints/<joint>` and
fruit poses from `world/fruit/<fruit>`, sampled at the log rate: the state shown is the last
sample at or before that time (at most one log period earlier).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from picksim.sim.recording.recording_reader import Recording

_FIRST_CONTACT = re.compile(r": first contact at ([0-9.eE+-]+) s")


@dataclass(frozen=True)
class FailureMoment:
    """When a fruit failed and the logged state then."""

    time_s: float
    event: str
    """The events-log line the time comes from."""
    sample_time_s: float
    """When the joint positions shown were logged (<= time_s)."""
    q: np.ndarray
    """Robot joint positions, in the robot's joint order."""
    fruit: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    """Fruit name -> (position, quaternion w x y z) logged at `sample_time_s`."""


def _events(rec: Recording) -> list[tuple[float, str]]:
    times = rec.times("/events")
    texts = rec.values("/events", "TextLog:text")
    rows = [(float(t), row[0] if row else "") for t, row in zip(times, texts)]
    return sorted(rows, key=lambda r: r[0])


def failure_time(rec: Recording, fruit: dict) -> tuple[float, str] | None:
    """(time, event line) of the failure of fruit record `fruit` (name, stage, reason), or None
    when the log holds no such line. The last matching line counts (a retried fruit's record
    is its second try)."""
    name, reason = fruit.get("name", ""), fruit.get("reason", "")
    wanted = {f"{name}: failed at {fruit.get('stage', '')}: {reason}", f"{name}: {reason}"}
    events = _events(rec)
    hits = [k for k, (_, text) in enumerate(events) if text in wanted]
    if not hits:
        return None
    k = hits[-1]
    if re.sub(r"\([^)]*\)", "", reason).startswith("robot touched"):
        for _, text in reversed(events[:k]):
            match = _FIRST_CONTACT.search(text) if text.startswith(f"{name}:") else None
            if match:
                return float(match.group(1)), text
    return events[k]


def _sample(rec: Recording, path: str, component: str, t: float) -> tuple[float, list] | None:
    times = rec.times(path)
    values = rec.values(path, component)
    if len(times) == 0 or len(values) != len(times):
        return None
    order = np.argsort(times, kind="stable")
    k = int(np.searchsorted(times[order], t + 1e-9, side="right")) - 1
    k = order[max(k, 0)]
    return float(times[k]), values[k]


def failure_moment(
    rec: Recording, fruit: dict, joint_names: list[str], fruit_names: list[str]
) -> FailureMoment | None:
    """The failure of fruit record `fruit` with the joints `joint_names` and the poses of
    `fruit_names` logged then; None when the recording lacks the event or any joint."""
    found = failure_time(rec, fruit)
    if found is None:
        return None
    t, event = found
    q, sample_t = [], t
    for joint in joint_names:
        got = _sample(rec, f"/plots/joints/{joint}", "Scalars:scalars", t)
        if got is None:
            return None
        sample_t, value = got
        q.append(float(np.ravel(value)[0]))
    poses = {}
    for name in fruit_names:
        path = f"/world/fruit/{name}"
        pos = _sample(rec, path, "Transform3D:translation", t)
        quat = _sample(rec, path, "Transform3D:quaternion", t)
        if pos is None or quat is None:
            continue
        x, y, z, w = np.ravel(quat[1]).astype(float)  # Rerun's order is x y z w
        poses[name] = (np.ravel(pos[1]).astype(float), np.array([w, x, y, z]))
    return FailureMoment(t, event, sample_t, np.array(q), poses)
