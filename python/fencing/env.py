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


class _GameEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, core):
        self._core = core
        self.observation_space = spaces.Box(_OBS_LOW, _OBS_HIGH, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(ACTION_LEN,), dtype=np.float32)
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
        return np.asarray(obs, dtype=np.float32), float(reward), bool(terminated), False, info


class DefenderEnv(_GameEnv):
    """The robot's side of the game against ``attacker``."""

    def __init__(self, attacker: str = "person"):
        super().__init__(_fencing.DefenderCore(attacker))
        self.attacker = attacker


class AttackerEnv(_GameEnv):
    """The person's side of the game against ``defender``."""

    def __init__(self, defender: str = "heuristic"):
        super().__init__(_fencing.AttackerCore(defender))
        self.defender = defender
