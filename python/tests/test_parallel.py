"""The parallel (PettingZoo) and vectorised forms (issue 19)."""

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from fencing import AttackerEnv, DefenderVectorEnv, _fencing
from fencing.parallel import FencingParallelEnv


def test_pettingzoos_parallel_api_test_passes_through_a_whole_game():
    # 2100 cycles: past the round's 2000 ticks, so the end of the game is checked too.
    parallel_api_test(FencingParallelEnv(), num_cycles=2100)


def test_with_a_still_attacker_the_duel_is_the_attacker_environment_tick_for_tick():
    # An attacker that never moves is the same one tick late or not, so the duel with the
    # heuristic's own actions handed in must be the attacker environment (the heuristic inside)
    # tick for tick: the defender's side of the duel is the loop's.
    seed = 4
    duel = FencingParallelEnv()
    heuristic = _fencing.LibraryPolicy("heuristic", "defender")
    heuristic.reset_for_game(seed)
    obs, infos = duel.reset(seed=seed)
    still = np.zeros(6, dtype=np.float32)

    def duel_step(obs, infos):
        decides = infos["defender"]["decides"]
        d = np.asarray(heuristic.act(obs["defender"].tolist()), dtype=np.float32) if decides else np.full(6, np.nan, np.float32)
        return duel.step({"defender": d, "attacker": still})

    # The attacker environment's reset plays tick 0 (the heuristic inside): the duel's first step.
    obs, rew, term, trunc, infos = duel_step(obs, infos)
    total = rew["attacker"]
    single = AttackerEnv("heuristic")
    single.reset(seed=seed)
    ticks = 1
    while True:
        obs, rew, term, trunc, infos = duel_step(obs, infos)
        _, r, t, _, info = single.step(still)
        assert infos["attacker"]["record"] == info["record"], f"tick {ticks}"
        assert rew["attacker"] == r and rew["defender"] == -r
        total += r
        ticks += 1
        if term["attacker"]:
            assert t and duel.agents == []
            break
    assert ticks == infos["attacker"]["summary"]["loop_ticks"], ticks  # paused ticks included
    assert infos["attacker"]["summary"]["score"]["total"] == total


def test_hostile_actions_in_the_duel():
    env = FencingParallelEnv()
    with pytest.raises(RuntimeError):
        env.step({"defender": np.zeros(6), "attacker": np.zeros(6)})
    env.reset(seed=1)
    with pytest.raises(ValueError, match="attacker"):
        env.step({"defender": np.zeros(6)})
    with pytest.raises(ValueError, match="shape"):
        env.step({"defender": np.zeros(5), "attacker": np.zeros(6)})
    with pytest.raises(ValueError, match="referee"):
        env.step({"defender": np.zeros(6), "attacker": np.zeros(6), "referee": np.zeros(6)})
    # NaN holds, far out of range is clipped: the game goes on.
    obs, _, term, _, _ = env.step({"defender": np.full(6, np.nan), "attacker": np.full(6, np.nan)})
    obs, _, term, _, _ = env.step({"defender": np.full(6, 1e9), "attacker": np.full(6, -1e9)})
    assert not term["defender"] and all(np.all(np.isfinite(o)) for o in obs.values())
    with pytest.raises(ValueError):
        env.observation_space("referee")


def test_the_vector_form_plays_the_loops_games_and_resets_with_the_next_seed():
    n = 3
    env = DefenderVectorEnv("stab", num_envs=n)
    obs, info = env.reset(seed=10)
    assert obs.shape == (n, 25)
    policies = [_fencing.LibraryPolicy("heuristic", "defender") for _ in range(n)]
    for i, p in enumerate(policies):
        p.reset_for_game(10 + i)
    finished = {}
    while len(finished) < n:
        actions = np.stack([np.asarray(p.act(o.tolist()), dtype=np.float32) for p, o in zip(policies, obs)])
        obs, rewards, terminated, truncated, infos = env.step(actions)
        for i in np.flatnonzero(terminated):
            finished[int(infos["seed"][i])] = int(infos["score"][i])
            # The next game of this environment: seed + n, its defender seeded as the game is.
            policies[i].reset_for_game(int(infos["seed"][i]) + n)
    # The same games as the loop's (`fencing simulate --defender heuristic --attacker stab`).
    for seed, score in finished.items():
        assert score == _fencing.simulate("heuristic", "stab", seed)[0], seed
    assert sorted(finished) == [10, 11, 12]
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((n + 1, 6)))
