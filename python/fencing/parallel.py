"""Both sides of the game at once, as a PettingZoo ``ParallelEnv`` (needs ``pettingzoo``).

``FencingParallelEnv()``: agents ``"defender"`` (the robot) and ``"attacker"`` (the person's bat),
each with observation v1 and action v1 as in ``fencing.env``, one tick of the runtime's own
simulated game per step (plant, controller, safety limits, tracker and filter, rules). Rewards
are the official score's change over the tick: the attacker's is it, the defender's minus it
(zero-sum). Both terminate at the round's end; nothing truncates.

**The loop is not simultaneous**, and this form is one tick off for the attacker: in the
runtime's tick the defender decides on what it reads at the start, the robot moves, and then the
person decides its next move on what it sees at the end. A parallel step asks both at once, so
here the attacker's action answers the observation the previous step returned (the end of the
previous tick) and moves the bat one tick (10 ms) later than the loop would: a tenth or less of
a person's reaction time. The defender's side is exactly the loop's; ``DefenderEnv`` and
``AttackerEnv`` are the exact single-agent forms (``runtime/tests/game_env.rs`` checks this
environment tick for tick against the loop with its attacker one tick late).

On a tick without a track the defender has no decision (the arm holds, as the loop asks no
policy then): its action is not used, and ``infos["defender"]["decides"]`` says so beforehand,
with the observation of the last tick that had one. ``infos[agent]`` also holds the tick's
record (the runtime's own: events, contacts, interventions, truth; the person's tones are its
``frame.events``) and, at the end, the game's ``summary``.

Actions outside [-1, 1] are clipped as the runtime clips a policy's; a NaN holds the arm or the
bat (as a policy's NaN does); a wrong shape, or a missing agent, is a ``ValueError``.
"""

from __future__ import annotations

import functools
import json

import numpy as np
from pettingzoo import ParallelEnv

from . import _fencing
from .env import ACTION_LEN, OBSERVATION_LEN, _action_space, _observation_space

AGENTS = ("defender", "attacker")


class FencingParallelEnv(ParallelEnv):
    metadata = {"name": "fencing_v1", "render_modes": []}

    def __init__(self):
        self._core = _fencing.DuelCore()
        self.possible_agents = list(AGENTS)
        self.agents = []
        self._rng = np.random.default_rng()
        self._defender_obs = np.zeros(OBSERVATION_LEN, dtype=np.float32)

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent):
        self._check_agent(agent)
        return _observation_space()

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent):
        self._check_agent(agent)
        return _action_space()

    def _check_agent(self, agent):
        if agent not in AGENTS:
            raise ValueError(f"agent {agent!r}: the agents are {AGENTS}")

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is None:
            seed = int(self._rng.integers(0, 2**63 - 1))
        else:
            # The next unseeded reset follows from this one, as Gymnasium's do.
            self._rng = np.random.default_rng(seed)
        d, decides, a = self._core.reset(int(seed))
        self.agents = list(AGENTS)
        self._defender_obs = np.asarray(d, dtype=np.float32)
        obs = {"defender": self._defender_obs.copy(), "attacker": np.asarray(a, dtype=np.float32)}
        infos = {"defender": {"seed": int(seed), "decides": bool(decides)}, "attacker": {"seed": int(seed)}}
        return obs, infos

    def step(self, actions):
        if not self.agents:
            raise RuntimeError("step after the game ended: call reset")
        missing = [a for a in AGENTS if a not in actions]
        if missing:
            raise ValueError(f"actions for {missing} missing: both agents act every tick")
        unknown = [a for a in actions if a not in AGENTS]
        if unknown:
            raise ValueError(f"actions for {unknown}: the agents are {AGENTS}")
        acts = {}
        for agent in AGENTS:
            x = np.asarray(actions[agent], dtype=np.float32)
            if x.shape != (ACTION_LEN,):
                raise ValueError(f"{agent}: an action v1 has shape ({ACTION_LEN},), this one {x.shape}")
            acts[agent] = x.tolist()
        d, decides, a, reward, terminated, record, summary = self._core.step(acts["defender"], acts["attacker"])
        record = json.loads(record)
        record.pop("compute_ns", None)  # wall-clock: kept out so the same seed gives the same info
        if decides:
            self._defender_obs = np.asarray(d, dtype=np.float32)
        obs = {"defender": self._defender_obs.copy(), "attacker": np.asarray(a, dtype=np.float32)}
        rewards = {"defender": -float(reward), "attacker": float(reward)}
        terms = {agent: bool(terminated) for agent in AGENTS}
        truncs = {agent: False for agent in AGENTS}
        infos = {"defender": {"record": record, "decides": bool(decides)}, "attacker": {"record": record}}
        if summary is not None:
            s = json.loads(summary)
            for agent in AGENTS:
                infos[agent]["summary"] = s
        if terminated:
            self.agents = []
        return obs, rewards, terms, truncs, infos
