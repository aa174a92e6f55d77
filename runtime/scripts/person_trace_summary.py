#!/usr/bin/env python3
"""Summarise a person_trace CSV (runtime/examples/person_trace.rs): where a game's 20 s go.

    python3 runtime/scripts/person_trace_summary.py OUT.csv [--by-game]

Prints, per game on average: the seconds spent in each phase of the person model and the penalty
points taken in each, the entries
into the target (true bat) with their length and points, the share of holds that never entered
the target, how the holds ended (never in; the robot's bat within 8 cm of the person's; or
still in and clear of it, when the person left of its own accord), and the belief-free geometry
of the holds (how far the planned tip was from the target centre). Standard library only.
"""
import collections
import csv
import math
import statistics
import sys

CENTRE = (0.75, -0.10, 1.10)  # the default arena's target centre, metres
TICK_S = 0.01
NEAR_M = 0.08  # a hold that ends with the bats' surfaces closer than this ended on the robot's approach


def main(path):
    games = collections.defaultdict(list)
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            games[(row["person"], row["game"])].append(row)
    n = len(games)
    if n == 0:
        sys.exit(f"{path}: no rows")
    phase_time = collections.Counter()
    penalty_by_phase = collections.Counter()
    entries = []
    holds = []
    for rows in games.values():
        stay = None
        hold = None
        for r in rows:
            phase_time[r["phase"]] += TICK_S
            if float(r["delta"]) < 0:
                penalty_by_phase[r["phase"]] += float(r["delta"])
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
                    hold = {"in": False, "goal": [], "recent": collections.deque(maxlen=15)}
                hold["in"] |= inside
                hold["recent"].append(inside)
                hold["goal"].append(math.dist([float(r[k]) for k in ("gx", "gy", "gz")], CENTRE))
                hold["clearance"] = bat_clearance(r)
            elif hold is not None:
                holds.append(hold)
                hold = None
        if stay is not None:
            entries.append(stay)
        if hold is not None:
            holds.append(hold)
    print(f"{n} games")
    print("seconds per game by phase:", {k: round(v / n, 2) for k, v in phase_time.most_common()})
    print("penalty points per game by phase:", {k: round(v / n, 1) for k, v in sorted(penalty_by_phase.items(), key=lambda kv: kv[1])})
    if entries:
        print(f"entries into the target per game {len(entries) / n:.2f}, mean length {statistics.mean(e['ticks'] for e in entries) * TICK_S:.2f} s, "
              f"mean untouched ticks {statistics.mean(e['points'] for e in entries):.1f}")
    openings(games)
    if holds:
        never = sum(1 for h in holds if not h["in"]) / len(holds)
        goals = sorted(statistics.median(h["goal"]) for h in holds)
        print(f"holds per game {len(holds) / n:.2f}, never in the target {100 * never:.0f} %, "
              f"median planned tip distance from the centre {goals[len(goals) // 2]:.3f} m")
        ends = collections.Counter(hold_end(h) for h in holds)
        lengths = collections.defaultdict(list)
        for h in holds:
            lengths[hold_end(h)].append(len(h["goal"]) * TICK_S)
        print("holds ended: " + ", ".join(f"{k} {100 * v / len(holds):.0f} % (mean {statistics.mean(lengths[k]):.2f} s)" for k, v in ends.most_common()))


def hold_end(h):
    """How a hold ended, from its last tick."""
    if not h["in"]:
        return "never in"
    if h["clearance"] < NEAR_M:
        return "robot's bat near"
    if any(h["recent"]):
        return "left in and clear"
    return "silent at the end"


def bat_clearance(r):
    """The gap between the two bats' surfaces (both 3 cm radius), metres, by sampling both axes."""
    a = [(float(r["atx"]), float(r["aty"]), float(r["atz"])), (float(r["agx"]), float(r["agy"]), float(r["agz"]))]
    d = [(float(r["dtx"]), float(r["dty"]), float(r["dtz"])), (float(r["dgx"]), float(r["dgy"]), float(r["dgz"]))]
    pts = lambda e: [tuple(e[0][k] + (e[1][k] - e[0][k]) * i / 12 for k in range(3)) for i in range(13)]
    return min(math.dist(p, q) for p in pts(a) for q in pts(d)) - 0.06


def openings(games):
    """Each weighing of an opening once (a new op_at): which of the person's two demands failed."""
    seen = []
    for rows in games.values():
        last = None
        for r in rows:
            if "op_at" not in r or r["op_at"] == last or float(r["op_at"]) == 0.0:
                continue
            last = r["op_at"]
            seen.append({k: float(r[k]) for k in ("op_clear", "op_clear_need", "op_margin", "op_margin_need", "op_open", "op_impatient")})
    if not seen:
        return
    n = len(seen)
    clear_short = sum(1 for o in seen if o["op_clear"] < o["op_clear_need"])
    margin_short = sum(1 for o in seen if o["op_margin"] < o["op_margin_need"])
    print(f"openings weighed {n} (per game {n / len(games):.0f}): open {100 * sum(o['op_open'] for o in seen) / n:.0f} %, "
          f"out of patience {100 * sum(o['op_impatient'] for o in seen) / n:.0f} %; "
          f"clearance short {100 * clear_short / n:.0f} %, margin short {100 * margin_short / n:.0f} %")
    med = lambda k: statistics.median(o[k] for o in seen)
    print(f"  median clearance {med('op_clear'):.3f} m (demanded {med('op_clear_need'):.3f}), "
          f"median margin {med('op_margin'):.3f} s (demanded {med('op_margin_need'):.3f})")


def by_game(path):
    """Per game of the session (0 = the first): the mean score, and for each tactic the share of
    the played ticks it was in play and the points made under it, per person."""
    ticks = collections.defaultdict(collections.Counter)
    points = collections.defaultdict(collections.Counter)
    totals = collections.defaultdict(int)
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            g = int(r["game"])
            d = int(float(r["delta"]))
            ticks[g][r["tactic"]] += 1
            points[g][r["tactic"]] += d
            totals[(r["person"], g)] += d
    if not ticks:
        sys.exit(f"{path}: no rows")
    names = ["stab", "slash", "feint", "evasive", "wait", "lure"]
    print("game   mean  " + "  ".join(f"{n:>14}" for n in names) + "   (share of time, points a game)")
    for g in sorted(ticks):
        persons = [s for (p, gg), s in totals.items() if gg == g]
        all_ticks = sum(ticks[g].values())
        cells = [f"{100 * ticks[g][n] / all_ticks:5.1f}% {points[g][n] / len(persons):+7.1f}" for n in names]
        print(f"{g:4d} {sum(persons) / len(persons):6.1f}  " + "  ".join(cells))


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[2] == "--by-game":
        by_game(sys.argv[1])
    elif len(sys.argv) == 2:
        main(sys.argv[1])
    else:
        sys.exit(__doc__)
