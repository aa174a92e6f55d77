"""The Fencing Game's own simulation, stepped from Python.

``fencing.env.DefenderEnv`` and ``fencing.env.AttackerEnv`` are Gymnasium environments over the
runtime's game (``runtime/src/env.rs``): the same game ``fencing simulate`` plays, not a copy.
"""

from . import _fencing  # noqa: F401  (the extension; built by maturin)
from .env import AttackerEnv, DefenderEnv  # noqa: F401

__all__ = ["AttackerEnv", "DefenderEnv"]
