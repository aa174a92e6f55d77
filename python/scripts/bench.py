"""Steps per second through the Python environments, beside `fencing bench`'s `game.environment`
(the same games, heuristic against stab, seeds 1..N, the heuristic's actions handed in):
python python/scripts/bench.py [GAMES]. Prints JSON.

- `single`: `DefenderEnv`, one game at a time, the heuristic's actions (from the runtime's own
  heuristic, called from Python each step);
- `vector_N`: `DefenderVectorEnv` with N games stepped together in Rust per call (both cores),
  the same heuristic actions (N calls from Python a step), and with still actions (zeros: the
  environments' own cost, no policy);
- `duel`: `FencingParallelEnv`, heuristic and a still attacker (needs pettingzoo).
"""

import json
import sys
import time

import numpy as np

from fencing import DefenderEnv, DefenderVectorEnv, _fencing


def single(games: int) -> dict:
    env = DefenderEnv("stab")
    heuristic = _fencing.LibraryPolicy("heuristic", "defender")
    steps, walls = 0, []
    for g in range(games):
        seed = g + 1
        heuristic.reset_for_game(seed)
        t = time.perf_counter()
        obs, _ = env.reset(seed=seed)
        while True:
            obs, _, terminated, _, _ = env.step(np.asarray(heuristic.act(obs.tolist()), dtype=np.float32))
            steps += 1
            if terminated:
                break
        walls.append(time.perf_counter() - t)
    walls.sort()
    return {"games": games, "steps_per_s": steps / sum(walls), "game_wall_s_median": walls[len(walls) // 2]}


def vector(n: int, steps: int, policy: bool) -> dict:
    env = DefenderVectorEnv("stab", num_envs=n)
    obs, _ = env.reset(seed=1)
    policies = [_fencing.LibraryPolicy("heuristic", "defender") for _ in range(n)]
    for i, p in enumerate(policies):
        p.reset_for_game(1 + i)
    still = np.zeros((n, 6), dtype=np.float32)
    t = time.perf_counter()
    for _ in range(steps):
        if policy:
            actions = np.stack([np.asarray(p.act(o.tolist()), dtype=np.float32) for p, o in zip(policies, obs)])
        else:
            actions = still
        obs, _, terminated, _, infos = env.step(actions)
        for i in np.flatnonzero(terminated):
            policies[i].reset_for_game(int(infos["seed"][i]) + n)
    wall = time.perf_counter() - t
    return {"envs": n, "calls": steps, "env_steps_per_s": n * steps / wall, "policy": "heuristic" if policy else "still"}


def duel(ticks: int) -> dict:
    from fencing.parallel import FencingParallelEnv

    env = FencingParallelEnv()
    heuristic = _fencing.LibraryPolicy("heuristic", "defender")
    heuristic.reset_for_game(1)
    obs, infos = env.reset(seed=1)
    still = np.zeros(6, dtype=np.float32)
    t = time.perf_counter()
    done = 0
    while done < ticks:
        d = np.asarray(heuristic.act(obs["defender"].tolist()), dtype=np.float32)
        obs, _, term, _, infos = env.step({"defender": d, "attacker": still})
        done += 1
        if term["defender"]:
            heuristic.reset_for_game(1)
            obs, infos = env.reset(seed=1)
    return {"ticks": ticks, "steps_per_s": ticks / (time.perf_counter() - t)}


def main(games: int) -> None:
    out = {"single": single(games)}
    for n in (1, 2, 8):
        out[f"vector_{n}_heuristic"] = vector(n, 1000, True)
        out[f"vector_{n}_still"] = vector(n, 1000, False)
    try:
        out["duel"] = duel(2000)
    except ImportError as e:
        out["duel"] = f"not run: {e}"
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2)
