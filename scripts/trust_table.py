"""The trust table of an evaluation: per scene, what was picked out of what could be, contacts,
episodes that ended early, and (with `picksim eval --oracle`) the oracle's view.

    .venv/bin/python scripts/trust_table.py out/eval [--worst]

Reads DIR/episodes/*.json (what `picksim eval` stores as each episode finishes), so it also
works on an evaluation that is still running. Columns:
- picked / oracle / fast / all: fruit picked, fruit the reachability oracle calls reachable,
  fruit the episode's fast stance search found a stance for, all fruit tried;
- success over oracle-reachable and over all fruit (pooled), and the worst episode's;
- coverage: oracle-reachable fruit for which the fast search found a stance; "fast not oracle":
  fruit the fast search found that the oracle calls unreachable (must be 0);
- episodes with robot contacts, episodes with fruit never attempted (ended early), errors.
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path


def _load(out: Path) -> list[dict]:
    rows = []
    for f in sorted((out / "episodes").glob("*.json")):
        rows.append(json.loads(f.read_text()))
    return rows


def _pct(num: int, den: int) -> str:
    return f"{100.0 * num / den:.1f}%" if den else "n/a"


def table(rows: list[dict]) -> str:
    groups: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        groups[r["spec"]["scene"]].append(r)
    head = (
        "| scene | episodes | picked / oracle / fast / all | success over oracle-reachable "
        "(worst episode) | success over all (worst) | fast-search coverage of the oracle | "
        "fast not oracle | episodes with robot contacts | episodes ending early | errors |"
    )
    lines = [head, "|" + "---|" * 10]
    for scene, members in sorted(groups.items()):
        ok = [r["metrics"] for r in members if r["status"] == "ok"]
        picked = oracle = fast = total = covered = wrong = 0
        worst_oracle, worst_all = 1.0, 1.0
        has_oracle = all("oracle_reachable" in f for m in ok for f in m["fruit"])
        for m in ok:
            fruit = m["fruit"]
            p = sum(f["picked"] for f in fruit)
            picked += p
            total += len(fruit)
            fast += sum(bool(f["reachable"]) for f in fruit)
            worst_all = min(worst_all, p / len(fruit)) if fruit else worst_all
            if has_oracle:
                reach = [f for f in fruit if f["oracle_reachable"]]
                oracle += len(reach)
                covered += sum(bool(f["reachable"]) for f in reach)
                wrong += sum(bool(f["reachable"]) and not f["oracle_reachable"] for f in fruit)
                if reach:
                    worst_oracle = min(worst_oracle, sum(f["picked"] for f in reach) / len(reach))
        contacts = sum(m["robot_obstacle_contacts"] > 0 for m in ok)
        early = sum(m.get("fruits_not_attempted", 0) > 0 for m in ok)
        o = str(oracle) if has_oracle else "-"
        lines.append(
            f"| {scene} | {len(members)} | {picked} / {o} / {fast} / {total} | "
            + (f"{_pct(picked, oracle)} ({100 * worst_oracle:.0f}%)" if has_oracle else "-")
            + f" | {_pct(picked, total)} ({100 * worst_all:.0f}%) | "
            + (_pct(covered, oracle) if has_oracle else "-")
            + f" | {wrong if has_oracle else '-'} | {contacts} | {early} | "
            + f"{len(members) - len(ok)} |"
        )
    return "\n".join(lines)


def reasons(rows: list[dict]) -> str:
    """Why oracle-reachable (or, without the oracle, all) unpicked fruit were not picked."""
    count: dict[tuple[str, str], int] = defaultdict(int)
    for r in rows:
        if r["status"] != "ok":
            continue
        for f in r["metrics"]["fruit"]:
            if f["picked"] or not f.get("oracle_reachable", True):
                continue
            reason = f["reason"].split(" (")[0][:90]
            count[(r["spec"]["scene"], f"{f['stage']}: {reason}")] += 1
    lines = [
        "| scene | unpicked (oracle-reachable) fruit: stage and reason | count |",
        "|---|---|---|",
    ]
    for (scene, why), n in sorted(count.items(), key=lambda kv: (kv[0][0], -kv[1])):
        lines.append(f"| {scene} | {why} | {n} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="a picksim eval --out folder")
    args = parser.parse_args()
    rows = _load(args.out)
    print(table(rows))
    print()
    print(reasons(rows))


if __name__ == "__main__":
    main()
