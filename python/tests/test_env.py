"""The Python environments are the runtime's game (issue 19): Gymnasium's own checker, the same
score tick for tick as the loop, hostile actions."""

import math

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from fencing import AttackerEnv, DefenderEnv, _fencing


@pytest.mark.parametrize("make", [lambda: DefenderEnv("stab"), lambda: AttackerEnv("heuristic")])
def test_gymnasiums_checker_passes(make):
    env = make()
    check_env(env, skip_render_check=True)


def play_defender(env, seed):
    heuristic = _fencing.LibraryPolicy("heuristic", "defender")
    heuristic.reset_for_game(seed)
    obs, info = env.reset(seed=seed)
    assert info["seed"] == seed
    total, ticks, last = 0.0, 0, None
    while True:
        obs, reward, terminated, truncated, info = env.step(np.asarray(heuristic.act(obs.tolist()), dtype=np.float32))
        assert not truncated
        total += reward
        ticks += info["ticks"]
        last = info
        if terminated:
            return total, ticks, last


@pytest.mark.parametrize("attacker,seed", [("stab", 1), ("person", 7)])
def test_the_defender_env_stepped_with_the_heuristic_is_the_simulated_game(attacker, seed):
    score, loop_ticks = _fencing.simulate("heuristic", attacker, seed)
    total, ticks, last = play_defender(DefenderEnv(attacker), seed)
    assert total == -score
    assert ticks == loop_ticks
    assert last["summary"]["score"]["total"] == score
    assert last["record"]["frame"]["score"] == score


def test_the_attacker_env_stepped_with_a_scripted_player_scores_as_its_game():
    # The loop's game of the same player started at the guard is the Rust test's
    # (runtime/tests/game_env.rs); here: a whole game through Python, rewards summing to the score.
    env = AttackerEnv("heuristic")
    stab = _fencing.LibraryPolicy("stab", "attacker")
    stab.reset_for_game(1)
    obs, _ = env.reset(seed=1)
    total = 0.0
    while True:
        obs, reward, terminated, _, info = env.step(np.asarray(stab.act(obs.tolist()), dtype=np.float32))
        total += reward
        if terminated:
            break
    assert total == info["summary"]["score"]["total"]


def test_hostile_actions_are_clipped_held_or_refused_never_a_crash():
    env = DefenderEnv("stab")
    env.reset(seed=3)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(5, dtype=np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((2, 6), dtype=np.float32))
    _, _, _, _, info = env.step(np.full(6, np.nan, dtype=np.float32))
    assert info["record"]["arm_mode"] != "Active", info["record"]["arm_mode"]
    obs, _, terminated, _, info = env.step(np.full(6, 1e30, dtype=np.float32))
    assert np.all(np.isfinite(obs)) and not terminated
    assert all(math.isfinite(q) for q in info["record"]["joint_position_rad"])
    with pytest.raises(ValueError, match="no-such"):
        DefenderEnv("no-such-attacker")
    with pytest.raises(ValueError, match="role"):
        _fencing.LibraryPolicy("heuristic", "referee")


def test_the_same_seed_is_the_same_game_and_another_seed_another():
    def first_steps(seed):
        env = DefenderEnv("person")
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for _ in range(50):
            obs, *_ = env.step(np.full(6, 0.3, dtype=np.float32))
            out.append(obs)
        return np.stack(out)

    a, b, c = first_steps(11), first_steps(11), first_steps(12)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_stepping_an_ended_game_is_an_error():
    env = AttackerEnv("heuristic")
    env.reset(seed=2)
    terminated = False
    while not terminated:
        _, _, terminated, _, _ = env.step(np.zeros(6, dtype=np.float32))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(6, dtype=np.float32))


def test_random_attacker_actions_need_the_trainers_bound():
    """Uniform random actions at action v1's scale fling the bat: the game pauses and is aborted.
    Scaled by ATTACKER_GAIN, the same draws play the whole round (what AttackerEnv's docstring
    says)."""
    from fencing.env import ATTACKER_GAIN

    assert ATTACKER_GAIN.shape == (6,) and np.all((ATTACKER_GAIN > 0) & (ATTACKER_GAIN < 1))

    def play(gain):
        env = AttackerEnv("heuristic")
        env.reset(seed=5)
        rng = np.random.default_rng(5)
        while True:
            a = rng.uniform(-1.0, 1.0, 6).astype(np.float32) * gain
            _, _, terminated, truncated, info = env.step(a)
            if terminated or truncated:
                return info["summary"]

    raw = play(np.ones(6, dtype=np.float32))
    assert raw["aborted"] and not raw["score"]["complete"], raw
    assert raw["score"]["ticks"] < 2000
    bounded = play(ATTACKER_GAIN)
    assert bounded["aborted"] is None and bounded["score"]["complete"], bounded
    assert bounded["score"]["ticks"] == 2000


def test_shaping_adds_its_term_to_the_reward_and_keeps_the_score_reward():
    seed = 3
    score, _ = _fencing.simulate("heuristic", "stab", seed)
    seen = []

    def near(obs, info):
        # The defender's bat centre's distance from the target, as the docstring's example.
        term = -0.01 * float(np.linalg.norm(0.5 * (obs[0:3] + obs[3:6])))
        seen.append(term)
        return term

    env = DefenderEnv("stab", shaping=near)
    heuristic = _fencing.LibraryPolicy("heuristic", "defender")
    heuristic.reset_for_game(seed)
    obs, _ = env.reset(seed=seed)
    shaped, unshaped, steps = 0.0, 0.0, 0
    while True:
        obs, reward, terminated, _, info = env.step(np.asarray(heuristic.act(obs.tolist()), dtype=np.float32))
        assert reward == pytest.approx(info["score_reward"] + seen[-1])
        shaped += reward
        unshaped += info["score_reward"]
        steps += 1
        if terminated:
            break
    # The game itself is untouched by shaping: the same score as the loop's.
    assert unshaped == -score
    assert len(seen) == steps
    assert shaped == pytest.approx(-score + sum(seen))
    assert sum(seen) < 0.0


@pytest.mark.parametrize("bad", [lambda o, i: float("nan"), lambda o, i: "much", lambda o, i: None])
def test_a_shaping_term_that_is_not_a_finite_number_is_refused(bad):
    env = AttackerEnv("heuristic", shaping=bad)
    env.reset(seed=1)
    with pytest.raises(ValueError, match="shaping returned"):
        env.step(np.zeros(6, dtype=np.float32))
    with pytest.raises(ValueError, match="shaping"):
        DefenderEnv("stab", shaping=3.0)


def test_the_parallel_form_is_reachable_under_fencing_env():
    import fencing.env
    from fencing.parallel import FencingParallelEnv

    assert fencing.env.FencingParallelEnv is FencingParallelEnv
