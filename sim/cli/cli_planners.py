"""`picksim planners`: every arm planner `--planner` accepts, where it comes from, what it is.

One row per planner: name, origin ("built-in" or the plugin's distribution and version), and its
description (first docstring line). Plugins (entry-point group `picksim.planners`, see
`planner.registry`) are imported and built once here, with no options, to tell whether they
work: a broken one shows "BROKEN:" and why, one that a built-in (or an earlier plugin) shadows
shows "SHADOWED:" and by whom. Exit 0 either way: the listing is the report.
"""

from __future__ import annotations

import argparse

from picksim.planner.registry import PlannerInfo, catalog


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("planners", help="list the arm planners: built-in and from plugins")
    p.set_defaults(func=run)


def what(info: PlannerInfo) -> str:
    """The last column: the description, or why the planner cannot be used."""
    if info.status == "ok":
        return info.description
    return f"{info.status.upper()}: {info.reason}"


def run(args: argparse.Namespace) -> int:
    rows = [(i.name, i.origin, what(i)) for i in catalog()]
    name_w = max(len("name"), *(len(r[0]) for r in rows))
    origin_w = max(len("origin"), *(len(r[1]) for r in rows))
    print(f"{'name':<{name_w}}  {'origin':<{origin_w}}  description")
    for name, origin, text in rows:
        print(f"{name:<{name_w}}  {origin:<{origin_w}}  {text}")
    return 0
