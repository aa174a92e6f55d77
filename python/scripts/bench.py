"""Steps per second through the Python environment, beside `fencing bench`'s `game.environment`
(the same games, heuristic against stab, seeds 1..N, the heuristic's actions handed in):
python python/scripts/bench.py [GAMES]. Prints JSON."""

import json
import sys
import time

import numpy as np

from fencing import DefenderEnv, _fencing


def main(games: int) -> None:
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
    print(json.dumps({
        "games": games,
        "steps_per_s_one_core": steps / sum(walls),
        "game_wall_s_median": walls[len(walls) // 2],
    }))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2)
