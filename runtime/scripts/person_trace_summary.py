#!/usr/bin/env python3
"""Summarise a person_trace CSV (runtime/examples/person_trace.rs): where a game's 20 s go.

    python3 runtime/scripts/person_trace_summary.py OUT.csv

Prints, per game on average: the seconds spent in each phase of the person model, the entries
into the target (true bat) with their length and points, the share of holds that never entered
the target, and the belief-free geometry of the holds (how far the planned tip was from the
target centre). Standard library only.
"""
import collections
import csv
import math
import statistics
import sys

CENTRE = (0.75, -0.10, 1.10)  # the default arena's target centre, metres
TICK_S = 0.01


def main(path):
    games = collections.defaultdict(list)
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            games[(row["person"], row["game"])].append(row)
    n = len(games)
    if n == 0:
        sys.exit(f"{path}: no rows")
    phase_time = collections.Counter()
    entries = []
    holds = []
    for rows in games.values():
        stay = None
        hold = None
        for r in rows:
            phase_time[r["phase"]] += TICK_S
            inside = r["tin"] == "1"
            if inside and stay is None:
                stay = {"ticks": 0, "points": 0}
            if stay is not None:
                if inside:
                    stay["ticks"] += 1
                    stay["points"] += 1 if r["ttouch"] == "0" else 0
                else:
                    entries.append(stay)
                    stay = None
            if r["phase"] == "holding":
                if hold is None:
                    hold = {"in": False, "goal": []}
                hold["in"] |= inside
                hold["goal"].append(math.dist([float(r[k]) for k in ("gx", "gy", "gz")], CENTRE))
            elif hold is not None:
                holds.append(hold)
                hold = None
        if stay is not None:
            entries.append(stay)
        if hold is not None:
            holds.append(hold)
    print(f"{n} games")
    print("seconds per game by phase:", {k: round(v / n, 2) for k, v in phase_time.most_common()})
    if entries:
        print(f"entries into the target per game {len(entries) / n:.2f}, mean length {statistics.mean(e['ticks'] for e in entries) * TICK_S:.2f} s, "
              f"mean untouched ticks {statistics.mean(e['points'] for e in entries):.1f}")
    if holds:
        never = sum(1 for h in holds if not h["in"]) / len(holds)
        goals = sorted(statistics.median(h["goal"]) for h in holds)
        print(f"holds per game {len(holds) / n:.2f}, never in the target {100 * never:.0f} %, "
              f"median planned tip distance from the centre {goals[len(goals) // 2]:.3f} m")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
