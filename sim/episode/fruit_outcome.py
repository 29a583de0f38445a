"""What became of one fruit in an episode (a row of metrics.json's `fruit`)."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class FruitOutcome:
    name: str
    picked: bool = False
    reachable: bool = False
    attempted: bool = False
    not_attempted: bool = False
    """Never tried because the robot could not move (not a verdict on reachability)."""
    stage: str = ""
    reason: str = ""
    contacts: int = 0
    max_penetration_m: float = 0.0
    touched: list[str] = field(default_factory=list)
    replans: int = 0
    tries: int = 1
    """2 when the first try failed before the cup touched the fruit (no stance, the base or
    the arm could not get there) and the fruit was tried again after all the others."""
    peak_stem_force_n: float = 0.0
    detach_force_n: float = 0.0
    cycle_time_s: float = 0.0
    arm_time_s: float = 0.0
    joint_path_rad: float = 0.0
    tcp_path_m: float = 0.0
