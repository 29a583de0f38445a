"""`report.md` of an evaluation: per planner x scene summaries and paired planner comparisons."""

from __future__ import annotations

import json
import math
import re
from collections import Counter
from typing import TYPE_CHECKING

from picksim.planner.pick.reach_oracle import reason_class as stance_reason_class
from picksim.robots.arm_description import DEFAULT_ROBOT
from picksim.sim.evaluation.eval_stats import GroupSummary, PairedDiff, paired, summarise, wilson

if TYPE_CHECKING:
    from picksim.sim.evaluation.eval_pictures import ReportPictures


def _pct(x: float) -> str:
    return "n/a" if math.isnan(x) else f"{100 * x:.1f}%"


def _ci(ci: tuple[float, float]) -> str:
    lo, hi = ci
    return "n/a" if math.isnan(lo) else f"[{100 * lo:.1f}, {100 * hi:.1f}]"


def _num(x: float, fmt: str = ".2f") -> str:
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines


def _success_table(groups: list[GroupSummary]) -> list[str]:
    rows = [
        [
            g.scene,
            f"{g.sway:g}",
            g.planner,
            f"{g.episodes - g.errors}/{g.episodes}",
            f"{g.picked}/{g.reachable}/{g.fruits}",
            _pct(g.success_reachable),
            _ci(g.success_reachable_ci),
            _pct(g.success_all),
            _ci(g.success_all_ci),
            f"{g.episodes_with_contacts} ({g.contact_steps} steps, {g.max_penetration_m:.4f} m)",
            str(g.replans),
        ]
        for g in groups
    ]
    header = ["scene", "sway m", "planner", "episodes ok", "picked/reachable/all"]
    header += ["success reachable", "95% CI", "success all", "95% CI"]
    header += ["episodes with contacts (steps, max pen.)", "replans"]
    return _table(header, rows)


def _time_table(groups: list[GroupSummary]) -> list[str]:
    stages = sorted({s for g in groups for s in g.planning_s_per_episode})
    rows = [
        [
            g.scene,
            f"{g.sway:g}",
            g.planner,
            _num(g.cycle_with_base_s, ".1f"),
            _num(g.cycle_arm_only_s, ".1f"),
            _num(g.picks_per_hour, ".0f"),
            *[_num(g.planning_s_per_episode.get(s, math.nan), ".3g") for s in stages],
            _num(g.joint_path_rad_per_pick),
            _num(g.tcp_path_m_per_pick),
        ]
        for g in groups
    ]
    header = ["scene", "sway m", "planner", "cycle s (with base)", "cycle s (arm only)"]
    header += ["picks/h", *[f"plan {s} s/ep" for s in stages]]
    header += ["joint path rad/pick", "TCP path m/pick"]
    return _table(header, rows)


def _paired_table(diffs: list[PairedDiff]) -> list[str]:
    rows = [
        [
            d.scene,
            f"{d.sway:g}",
            f"{d.a} - {d.b}",
            d.metric,
            str(d.n),
            _num(d.mean_diff, ".4f"),
            f"[{_num(d.ci[0], '.4f')}, {_num(d.ci[1], '.4f')}]",
            f"{d.a_higher}/{d.equal}/{d.a_lower}",
            _num(d.p_value, ".3g"),
        ]
        for d in diffs
    ]
    header = ["scene", "sway m", "a - b", "metric", "paired episodes", "mean diff", "95% CI"]
    header += ["a higher/equal/lower", "Wilcoxon p"]
    return _table(header, rows)


def _oracle_groups(rows: list[dict]) -> dict[tuple, dict]:
    """Per (scene, sway, planner), over the fruit the oracle judged (`eval --oracle`): counts of
    oracle-reachable fruit, those picked, those with a stance found (not counting fruit never
    attempted: the robot could not move), stances found for fruit the oracle calls unreachable,
    and the oracle's seconds per episode. Fruit records are read defensively (fields may be
    missing in older results)."""
    groups: dict[tuple, dict] = {}
    for r in rows:
        if r["status"] != "ok":
            continue
        judged = [
            f
            for f in json.loads(r.get("fruit") or "[]")
            if isinstance(f, dict) and f.get("oracle_reachable") is not None
        ]
        if not judged:
            continue
        g = groups.setdefault(
            (r["scene"], r["sway"], r["planner"]),
            {"fruits": 0, "reach": 0, "picked": 0, "tried": 0, "found": 0, "bad": 0, "s": []},
        )
        for f in judged:
            ok, found = bool(f["oracle_reachable"]), bool(f.get("reachable"))
            g["fruits"] += 1
            g["reach"] += ok
            g["picked"] += ok and bool(f.get("picked"))
            g["tried"] += ok and not f.get("not_attempted", False)
            g["found"] += ok and found and not f.get("not_attempted", False)
            g["bad"] += found and not ok
        if r.get("oracle_wall_time_s") is not None:
            g["s"].append(float(r["oracle_wall_time_s"]))
    return groups


def _oracle_table(rows: list[dict]) -> list[str]:
    groups = _oracle_groups(rows)
    out = []
    for (scene, sway, planner), g in sorted(groups.items()):
        success = g["picked"] / g["reach"] if g["reach"] else math.nan
        cover = g["found"] / g["tried"] if g["tried"] else math.nan
        seconds = sum(g["s"]) / len(g["s"]) if g["s"] else math.nan
        out.append(
            [
                scene,
                f"{sway:g}",
                planner,
                f"{g['reach']}/{g['fruits']}",
                f"{g['picked']}/{g['reach']}",
                _pct(success),
                _ci(wilson(g["picked"], g["reach"])),
                f"{g['found']}/{g['tried']}",
                _pct(cover),
                _ci(wilson(g["found"], g["tried"])),
                str(g["bad"]),
                _num(seconds, ".1f"),
            ]
        )
    header = ["scene", "sway m", "planner", "oracle-reachable/all", "picked/oracle-reachable"]
    header += ["success oracle-reachable", "95% CI", "stance found/oracle-reachable"]
    header += ["stance coverage", "95% CI", "stance found, oracle unreachable", "oracle s/ep"]
    return _table(header, out) if out else []


def reason_class(reason: str) -> str:
    """A failure reason without its particulars (counts, distances, body names)."""
    if re.sub(r"\([^)]*\)", "", reason).startswith("robot touched"):
        return "robot touched an obstacle"
    return stance_reason_class(reason)


def _reasons(rows: list[dict]) -> list[str]:
    counts: Counter = Counter()
    for r in rows:
        if r["status"] != "ok":
            counts[(r["planner"], "episode error: " + r["error"].split(":")[0])] += 1
            continue
        for f in json.loads(r.get("fruit") or "[]"):
            if not f["picked"]:
                counts[(r["planner"], reason_class(f["reason"]))] += 1
    rows_out = [[p, reason, str(n)] for (p, reason), n in sorted(counts.items())]
    return _table(["planner", "failure reason", "fruit"], rows_out) if rows_out else ["none"]


def _oracle_section(rows: list[dict]) -> list[str]:
    table = _oracle_table(rows)
    if not table:
        return []
    return [
        "## Reachability oracle",
        "",
        "The oracle (`--oracle`, planner/pick/reach_oracle.py) searches exhaustively for any "
        "stance passing the stance search's tests against the static world from the start pose "
        "(other fruit are not obstacles): an upper bound on what the fast search can find. "
        "Success and stance coverage over the fruit it can reach (Wilson 95%; coverage leaves "
        "out fruit never attempted). A stance found for a fruit the oracle calls unreachable "
        "should not happen (0).",
        "",
        *table,
        "",
    ]


def render_report(
    rows: list[dict], settings: dict, plots: list[str], pictures: ReportPictures | None = None
) -> str:
    """The whole report as Markdown text; `pictures` (eval_pictures) adds the scene pictures
    and the failure snapshots."""
    groups = summarise(rows)
    diffs = paired(rows)
    s = settings["settings"]
    prov = settings.get("provenance", {})
    lines = [
        "# picksim evaluation report",
        "",
        f"Scenes {', '.join(s['scenes'])}; seeds {s['seeds']}; planners {', '.join(s['planners'])};"
        f" robot {s.get('robot', DEFAULT_ROBOT)};"
        f" sway {', '.join(f'{x:g}' for x in s['sways'])} m; fruit cap {s['fruits'] or 'none'}.",
        f"{len(rows)} episodes; git {prov.get('git_revision', '?')}; host "
        f"{prov.get('host', {}).get('cpu', '?')} ({prov.get('host', {}).get('cores', '?')} cores);"
        f" {', '.join(f'{k} {v}' for k, v in prov.get('versions', {}).items())}.",
        "",
        "Success pools the fruit of the episodes (Wilson 95% interval). Contacts are MuJoCo "
        "contacts between the robot and anything but the target fruit (ground truth).",
        "",
        *(["## Scenes", "", *pictures.scenes, ""] if pictures and pictures.scenes else []),
        "## Success and contacts",
        "",
        *_success_table(groups),
        "",
        *_oracle_section(rows),
        "## Cycle time, throughput, planning time, path length",
        "",
        "Cycle time: mean over picked fruit (weighted by picks). Planning: mean seconds per "
        "episode and stage. Paths: executed, per picked fruit.",
        "",
        *_time_table(groups),
        "",
        "## Paired comparison (same scene, sway and seed)",
        "",
    ]
    if diffs:
        lines += _paired_table(diffs)
    else:
        lines.append("One planner only: nothing to pair.")
    lines += ["", "## Failure reasons", "", *_reasons(rows), ""]
    if pictures and pictures.failures:
        lines += ["### Snapshots", "", *pictures.failures, ""]
    if plots:
        lines += ["## Plots", ""] + [f"![{p}]({p})" for p in plots] + [""]
    return "\n".join(lines).rstrip() + "\n"
