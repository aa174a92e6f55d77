"""Gymnasium environments over the runtime's game.

Both sides of the game as ``gymnasium.Env``:

* ``DefenderEnv(attacker="person")``: the robot's side against a synthetic player of the
  library (``person``, ``stab``, ``slash``, ``feint``, ``evasive``, ``random``, or an ONNX
  attacker in the library). The reward is the defender's: minus the official score's change over
  the step's ticks (a tick without a track has no decision and is played inside the step).
* ``AttackerEnv(defender="heuristic")``: the person's side against a defender of the library.
  The reward is the score's change over the tick. The person starts at the synthetic players'
  guard, as a trained network does; the tones it hears are in ``info["record"]["frame"]["events"]``.

Spaces (the contract, ``policies/src/observation.rs`` and ``action.rs``):

* observation v1: 25 float32, each bat's tip and grip relative to the target centre in metres,
  their velocities in units of 5 m/s, then the elapsed fraction of the round. The contract scales
  but does not bound the bats' entries, so they are unbounded here; the elapsed fraction is in
  [0, 1].
* action v1: 6 float32 in [-1, 1], a translation and a rotation vector of the bat's centre per
  tick at the role's scale. Values outside are clipped exactly as the runtime clips a policy's;
  a NaN holds the arm (defender: the watchdog) or the bat (attacker), as a policy's NaN does. A
  wrong shape is a ``ValueError``.

**Shaping** (optional, off by default): ``DefenderEnv(attacker, shaping=f)`` and
``AttackerEnv(defender, shaping=f)`` add ``f(observation, info)`` to each step's reward, where
``observation`` is the step's returned observation and ``info`` its info (with the tick's record);
``info["score_reward"]`` keeps the unshaped reward (the score's change, signed for the side), so
that a shaped learner's return can still be read as a game score. A shaping term that is not a
finite number is a ``ValueError`` naming it. Example, a defender paid a little for keeping its
bat's centre near the target::

    def near(obs, info):
        centre = 0.5 * (obs[0:3] + obs[3:6])   # the defender's tip and grip, target frame
        return -0.01 * float(np.linalg.norm(centre))

    env = DefenderEnv("person", shaping=near)

``fencing.env.FencingParallelEnv`` is ``fencing.parallel.FencingParallelEnv`` (imported on first
use: it needs ``pettingzoo``).

``info`` holds the tick's ``record`` (the runtime's own record: events, contacts, interventions
by name, the truth; without its wall-clock compute time, so that the same seed and actions give
the same info), ``ticks`` (ticks the step played) and, at the end, the game's ``summary``.
Episodes end with ``terminated`` at the round's end; nothing truncates them.
"""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _fencing

OBSERVATION_LEN = _fencing.OBSERVATION_LEN
ACTION_LEN = _fencing.ACTION_LEN

_OBS_LOW = np.full(OBSERVATION_LEN, -np.inf, dtype=np.float32)
_OBS_HIGH = np.full(OBSERVATION_LEN, np.inf, dtype=np.float32)
_OBS_LOW[24], _OBS_HIGH[24] = 0.0, 1.0


def _observation_space():
    return spaces.Box(_OBS_LOW, _OBS_HIGH, dtype=np.float32)


def _action_space():
    return spaces.Box(-1.0, 1.0, shape=(ACTION_LEN,), dtype=np.float32)


class _GameEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, core, shaping=None):
        if shaping is not None and not callable(shaping):
            raise ValueError(f"shaping {shaping!r}: expected a function of (observation, info), or None")
        self._core = core
        self._shaping = shaping
        self.observation_space = _observation_space()
        self.action_space = _action_space()
        self._over = True

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None:
            # Gymnasium's own generator, seeded or not, picks the game's seed: recorded in info.
            seed = int(self.np_random.integers(0, 2**63 - 1))
        obs = np.asarray(self._core.reset(int(seed)), dtype=np.float32)
        self._over = False
        return obs, {"seed": int(seed)}

    def step(self, action):
        a = np.asarray(action, dtype=np.float32)
        if a.shape != (ACTION_LEN,):
            raise ValueError(f"an action v1 has shape ({ACTION_LEN},), this one {a.shape}")
        obs, reward, terminated, ticks, record, summary = self._core.step(a.tolist())
        record = json.loads(record)
        # The tick's compute time is a wall-clock measurement: kept out, so that the same seed and
        # actions give the same info (Gymnasium's checker asks it).
        record.pop("compute_ns", None)
        info = {"record": record, "ticks": ticks}
        if summary is not None:
            info["summary"] = json.loads(summary)
        self._over = terminated
        obs = np.asarray(obs, dtype=np.float32)
        reward = float(reward)
        if self._shaping is not None:
            info["score_reward"] = reward
            extra = self._shaping(obs, info)
            try:
                extra = float(extra)
            except (TypeError, ValueError):
                raise ValueError(f"shaping returned {extra!r}: expected a number") from None
            if not np.isfinite(extra):
                raise ValueError(f"shaping returned {extra!r}: expected a finite number")
            reward += extra
        return obs, reward, bool(terminated), False, info


class DefenderEnv(_GameEnv):
    """The robot's side of the game against ``attacker``."""

    def __init__(self, attacker: str = "person", shaping=None):
        super().__init__(_fencing.DefenderCore(attacker), shaping)
        self.attacker = attacker


#: The bound the project's trainers put on an attacker's action, per entry, as a fraction of action
#: v1's attacker scale: 0.025 m and 0.06 rad per tick at most (2.5 m/s, 6 rad/s). Multiply a
#: policy's [-1, 1] output by it before stepping an ``AttackerEnv`` (see there).
ATTACKER_GAIN = np.asarray(_fencing.ATTACKER_GAIN, dtype=np.float32)


class AttackerEnv(_GameEnv):
    """The person's side of the game against ``defender``.

    The action space is action v1's: [-1, 1] per entry, where 1 is 0.12 m and 0.6 rad per tick
    (12 m/s, 60 rad/s), above any person so that the normalisation never limits a synthetic
    player. Uniformly random actions at that scale fling the bat about: the tracker's filter
    gates such a bat as an outlier, the robot's safe hold pauses the game, and a game paused for
    10 s is aborted (``terminated``, with few ticks played). A learner should scale its output by
    ``ATTACKER_GAIN`` (what ``fencing train`` and ``fencing stackelberg`` do).
    """

    def __init__(self, defender: str = "heuristic", shaping=None):
        super().__init__(_fencing.AttackerCore(defender), shaping)
        self.defender = defender


class DefenderVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` defender games against ``attacker``, stepped together in Rust on every core
    (the GIL released): one call steps them all. Environment i plays seed ``seed + i`` first and
    then ``seed + i + num_envs``, ``seed + i + 2·num_envs``, …: a game that ends is reset in the
    same step (Gymnasium's same-step autoreset), its ``final_obs`` zeros as a single environment's
    is, and ``infos`` carries the finished games' ``seed``, ``score`` and ``true_score`` with
    their masks (``_score``…). Per-tick records are not returned here (the single environments
    have them): this form is for throughput."""

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP}

    def __init__(self, attacker: str = "person", num_envs: int = 2, threads: int | None = None):
        self._core = _fencing.DefenderVecCore(attacker, int(num_envs), threads)
        self.num_envs = int(num_envs)
        self.attacker = attacker
        self.single_observation_space = _observation_space()
        self.single_action_space = _action_space()
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is None:
            seed = int(np.random.default_rng().integers(0, 2**62))
        obs = np.asarray(self._core.reset(int(seed)), dtype=np.float32).reshape(self.num_envs, OBSERVATION_LEN)
        return obs, {"seed": np.arange(self.num_envs, dtype=np.uint64) + np.uint64(seed)}

    def step(self, actions):
        a = np.asarray(actions, dtype=np.float32)
        if a.shape != (self.num_envs, ACTION_LEN):
            raise ValueError(f"{self.num_envs} environments take actions of shape ({self.num_envs}, {ACTION_LEN}), not {a.shape}")
        obs, rewards, done, ticks, finished = self._core.step(a.reshape(-1).tolist())
        obs = np.asarray(obs, dtype=np.float32).reshape(self.num_envs, OBSERVATION_LEN)
        terminated = np.asarray(done, dtype=bool)
        infos = {"ticks": np.asarray(ticks, dtype=np.int64), "_ticks": np.ones(self.num_envs, dtype=bool)}
        if finished:
            mask = np.zeros(self.num_envs, dtype=bool)
            seeds = np.zeros(self.num_envs, dtype=np.uint64)
            scores = np.zeros(self.num_envs, dtype=np.int64)
            truths = np.zeros(self.num_envs, dtype=np.int64)
            for i, seed, score, truth in finished:
                mask[i], seeds[i], scores[i], truths[i] = True, seed, score, truth if truth is not None else 0
            infos.update({"seed": seeds, "_seed": mask, "score": scores, "_score": mask.copy(), "true_score": truths, "_true_score": mask.copy(),
                          "final_obs": np.zeros((self.num_envs, OBSERVATION_LEN), dtype=np.float32), "_final_obs": mask.copy()})
        return obs, np.asarray(rewards, dtype=np.float64), terminated, np.zeros(self.num_envs, dtype=bool), infos


def __getattr__(name):
    # PEP 562: the parallel form under this module's name too, without making pettingzoo a
    # requirement of the single-agent environments.
    if name == "FencingParallelEnv":
        from .parallel import FencingParallelEnv

        return FencingParallelEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
