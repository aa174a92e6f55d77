"""The Fencing Game's own simulation, stepped from Python.

``fencing.env.DefenderEnv`` and ``fencing.env.AttackerEnv`` are Gymnasium environments over the
runtime's game (``runtime/src/env.rs``): the same game ``fencing simulate`` plays, not a copy.
``fencing.env.DefenderVectorEnv`` steps N defender games in Rust per call, on every core.
``fencing.parallel.FencingParallelEnv`` is both sides at once for PettingZoo (needs
``pettingzoo``); ``fencing.onnx`` writes a policy trained in Python as the runtime's ONNX
contract (needs ``onnx``).
"""

from . import _fencing  # noqa: F401  (the extension; built by maturin)
from .env import AttackerEnv, DefenderEnv, DefenderVectorEnv  # noqa: F401

__all__ = ["AttackerEnv", "DefenderEnv", "DefenderVectorEnv"]
