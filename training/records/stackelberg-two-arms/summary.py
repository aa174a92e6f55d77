#!/usr/bin/env python3
"""The README's table of the two-arm ST-MADDPG runs, from the records beside this file.

    python3 training/records/stackelberg-two-arms/summary.py

One row per run folder (seed 1 here, seed 2 under seed-2/): the co-evolution's wall time (the
sum of games.jsonl's wall_s), the attacker's mean score over its last 10 games of co-evolution,
its evaluation against the heuristic (mean score, strikes per game, evaluation-heuristic.json),
and the leader's correction as a share of the leader's whole step (correction_norm over
protector_step_norm when the protector leads, la0-*, or attacker_step_norm, la1-*): the largest
and the median over the games after the first two. Standard library only.
"""
import json
import os

HERE = os.path.dirname(os.path.abspath(__file__))
CONFIGURATIONS = ["normal", "la0-50", "la0-500", "la0-1000", "la1-50", "la1-500", "la1-1000"]


def row(folder, configuration, seed):
    games = [json.loads(line) for line in open(os.path.join(folder, "games.jsonl"))]
    evaluation = json.load(open(os.path.join(folder, "evaluation-heuristic.json")))
    lead = "protector_step_norm" if configuration.startswith("la0") else "attacker_step_norm"
    shares = sorted(100 * g["correction_norm"] / g[lead] for g in games[2:] if g.get(lead))
    if configuration == "normal":
        share = "– (no leader)"
    elif not shares:
        share = "not recorded"
    else:
        share = f"{shares[-1]:.1e} % / {shares[len(shares) // 2]:.1e} %"
    wall_min = sum(g["wall_s"] for g in games) / 60
    last = sum(g["attacker_score"] for g in games[-10:]) / len(games[-10:])
    return f"| {configuration} | {seed} | {wall_min:.1f} | {last:.1f} | {evaluation['mean_score']:.1f} | {evaluation['mean_strikes']:.2f} | {share} |"


def main():
    print("| configuration | seed | co-evolution, min | attacker, last 10 games | vs heuristic, mean | strikes per game | correction's share of the leader's step, largest / median |")
    print("|---|---|---|---|---|---|---|")
    for seed, base in [(1, HERE), (2, os.path.join(HERE, "seed-2"))]:
        for c in CONFIGURATIONS:
            folder = os.path.join(base, c)
            if os.path.exists(os.path.join(folder, "evaluation-heuristic.json")):
                print(row(folder, c, seed))


if __name__ == "__main__":
    main()
