"""Train a defender with RLlib (PPO) on the PettingZoo environment, rollouts on a Ray cluster,
and export it as an ONNX policy of the library's contract (issue 19).

    python3 -m venv venv && venv/bin/pip install -r python/examples/requirements-rllib.txt
    VIRTUAL_ENV=$PWD/venv PATH=$PWD/venv/bin:$PATH maturin develop --manifest-path python/Cargo.toml
    venv/bin/python python/examples/rllib_defender.py --out runs/rllib --iterations 20
    fencing policy check runs/rllib/library/rllib-defender.onnx
    fencing simulate --library runs/rllib/library --defender rllib-defender --attacker person --games 10 --seed 1

``--address`` names a running cluster (``ray start --head`` on one machine, ``ray start
--address=HEAD:6379`` on the others, then ``--address auto`` or ``--address HEAD:6379``);
without it the script starts a local one. ``--env-runners`` rollout workers each step
``--envs-per-runner`` games; the learner runs in the driver.

**What is trained.** Both sides of ``fencing.parallel.FencingParallelEnv`` learn at once, each
with its own PPO module (the co-evolution of the seed's Algorithm 3 without its phases and
characterisation): the defender on minus the score, the attacker on the score. The example
exports the defender. With ``--opponent person`` the defender learns alone instead, against
the synthetic person of ``fencing.env.DefenderEnv`` (the person model plays inside the runtime and
hears its tones; each game's seed draws another person). The policies are Gaussians on an unbounded pre-action ``u``; the
environment gets ``tanh(u)`` (the defender) and ``tanh(u) * ATTACKER_GAIN`` (the attacker: the
bat's reach per tick that ``fencing train`` gives its learned attackers; a raw random attacker
crosses the safety line within a game and aborts it). So the deterministic policy the runtime
plays is ``tanh(mean(obs))``: the encoder's linear layers with their tanh, then the mean rows
of the policy head with a tanh, which is exactly a chain ``fencing.onnx.mlp_model`` describes
and the runtime evaluates without allocating. The script exports that chain with
``torch.onnx.export`` and checks it against the RLlib module on random observations.

**Seeds.** ``--seed`` seeds RLlib (``config.debugging(seed=...)``: the modules' initial
weights and each env runner's game seeds); wall-clock scheduling across workers still makes two
runs differ a little, as RLlib documents for more than one env runner.

Progress goes to stderr, one line per training iteration; the result (iterations, env steps,
wall time, the defender's and attacker's mean episode return) to ``OUT/record.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

AGENTS = ("defender", "attacker")


def make_env(_config=None):
    """The PettingZoo game with squashed (and, for the attacker, scaled) actions, for RLlib."""
    import gymnasium as gym
    from pettingzoo.utils.wrappers import BaseParallelWrapper
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    from fencing.env import ATTACKER_GAIN
    from fencing.parallel import FencingParallelEnv

    class Squashed(BaseParallelWrapper):
        """Actions in R^6, passed on as tanh(u) (defender) and tanh(u) * ATTACKER_GAIN."""

        def __init__(self, env):
            super().__init__(env)
            self._space = gym.spaces.Box(-np.inf, np.inf, (6,), np.float32)

        def action_space(self, agent):
            return self._space

        def step(self, actions):
            out = {}
            for agent, u in actions.items():
                a = np.tanh(np.asarray(u, dtype=np.float32))
                out[agent] = a * ATTACKER_GAIN if agent == "attacker" else a
            obs, rew, term, trunc, info = self.env.step(out)
            # RLlib keeps infos per agent; the tick's full record is large and unused here.
            return obs, rew, term, trunc, {a: {} for a in info}

        def reset(self, seed=None, options=None):
            obs, _ = self.env.reset(seed=seed, options=options)
            return obs, {a: {} for a in obs}

    return ParallelPettingZooEnv(Squashed(FencingParallelEnv()))


def make_person_env(_config=None):
    """The robot's side alone against the synthetic person (``fencing.env.DefenderEnv``: the
    person model plays inside the runtime, hearing its tones), with the defender's action
    squashed as in :func:`make_env`."""
    import gymnasium as gym

    from fencing.env import DefenderEnv

    class Squashed(gym.ActionWrapper):
        def __init__(self, env):
            super().__init__(env)
            self.action_space = gym.spaces.Box(-np.inf, np.inf, (6,), np.float32)

        def action(self, u):
            return np.tanh(np.asarray(u, dtype=np.float32))

    class Lean(gym.Wrapper):
        """Drops the tick's record from ``info`` (large, and unused here)."""

        def step(self, action):
            obs, rew, term, trunc, _ = self.env.step(action)
            return obs, rew, term, trunc, {}

        def reset(self, **kw):
            obs, _ = self.env.reset(**kw)
            return obs, {}

    return Lean(Squashed(DefenderEnv(attacker="person")))


def actor_layers(module):
    """The defender module's deterministic actor as [(W (in, out), b)]: the actor encoder's
    linear layers, then the policy head's mean rows (RLlib's diagonal Gaussian puts the means
    first, the log-sds after)."""
    import torch

    # The actor's own encoder, or the one it shares with the value function (vf_share_layers).
    encoder = getattr(module.encoder, "actor_encoder", None) or module.encoder.encoder
    linears = [m for m in encoder.modules() if isinstance(m, torch.nn.Linear)]
    head = [m for m in module.pi.modules() if isinstance(m, torch.nn.Linear)]
    layers = [(m.weight.detach().numpy().T.copy(), m.bias.detach().numpy().copy()) for m in linears + head[:-1]]
    last = head[-1]
    layers.append((last.weight.detach().numpy()[:6].T.copy(), last.bias.detach().numpy()[:6].copy()))
    return layers


def export_defender(module, path: str, name: str) -> float:
    """Write the defender's deterministic policy as ONNX (torch.onnx.export, then the contract's
    metadata); returns the largest difference from the RLlib module's tanh(mean) on 256 random
    observations."""
    import onnx
    import torch

    from fencing.onnx import add_metadata, mlp_forward

    layers = actor_layers(module)
    seq = []
    for w, b in layers:
        lin = torch.nn.Linear(w.shape[0], w.shape[1])
        with torch.no_grad():
            lin.weight.copy_(torch.from_numpy(w.T.copy()))
            lin.bias.copy_(torch.from_numpy(b))
        seq += [lin, torch.nn.Tanh()]
    net = torch.nn.Sequential(*seq).eval()
    torch.onnx.export(net, (torch.zeros(1, 25),), path, input_names=["obs"], output_names=["action"],
                      opset_version=18, dynamo=False)
    model = add_metadata(onnx.load(path), role="defender", name=name, producer="python/examples/rllib_defender.py")
    onnx.save(model, path)

    rng = np.random.default_rng(0)
    obs = rng.normal(0.0, 0.5, (256, 25)).astype(np.float32)
    with torch.no_grad():
        out = module.forward_inference({"obs": torch.from_numpy(obs)})["action_dist_inputs"][:, :6]
    want = np.tanh(out.numpy())
    got = np.stack([mlp_forward(layers, o) for o in obs])
    with torch.no_grad():
        got_torch = net(torch.from_numpy(obs)).numpy()
    return float(max(np.abs(got - want).max(), np.abs(got_torch - want).max()))


def _find(result, key):
    """The first value under `key` anywhere in RLlib's nested result dict (its layout moves
    between releases), or None."""
    if isinstance(result, dict):
        if key in result and not isinstance(result[key], dict):
            return result[key]
        for v in result.values():
            found = _find(v, key)
            if found is not None:
                return found
    return None


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="runs/rllib")
    p.add_argument("--iterations", type=int, default=20)
    p.add_argument("--env-runners", type=int, default=2)
    p.add_argument("--envs-per-runner", type=int, default=1)
    p.add_argument("--batch", type=int, default=8000, help="env steps per training iteration")
    p.add_argument("--hidden", type=int, default=64)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--address", default=None, help="a running Ray cluster (default: start a local one)")
    p.add_argument("--opponent", choices=["learned", "person"], default="learned",
                   help="learned: both sides of the PettingZoo game learn; person: the defender alone "
                        "against the synthetic person (fencing.env.DefenderEnv)")
    args = p.parse_args(argv)

    import ray
    import torch
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec
    from ray.tune.registry import register_env

    os.makedirs(args.out, exist_ok=True)
    torch.set_num_threads(1)
    ray.init(address=args.address, include_dashboard=False, log_to_driver=False)
    model = DefaultModelConfig(fcnet_hiddens=[args.hidden, args.hidden], fcnet_activation="tanh")
    config = (
        PPOConfig()
        .framework("torch")
        .env_runners(num_env_runners=args.env_runners, num_envs_per_env_runner=args.envs_per_runner,
                     rollout_fragment_length="auto")
    )
    if args.opponent == "learned":
        register_env("fencing_v1", make_env)
        config = (
            config.environment("fencing_v1")
            .multi_agent(policies=set(AGENTS), policy_mapping_fn=lambda agent_id, episode, **kw: agent_id)
            .rl_module(rl_module_spec=MultiRLModuleSpec(rl_module_specs={a: RLModuleSpec(model_config=model) for a in AGENTS}))
        )
    else:
        register_env("fencing_defender_v1", make_person_env)
        config = config.environment("fencing_defender_v1").rl_module(rl_module_spec=RLModuleSpec(model_config=model))
    config = (
        config
        .training(train_batch_size_per_learner=args.batch, minibatch_size=min(1000, args.batch), num_epochs=5,
                  lr=3e-4, gamma=0.99, lambda_=0.95)
        .debugging(seed=args.seed)
    )
    algo = config.build_algo()
    started = time.monotonic()
    history = []
    for i in range(args.iterations):
        r = algo.train()
        runners = r.get("env_runners", {})
        rets = runners.get("agent_episode_returns_mean") or runners.get("module_episode_returns_mean") or {}
        if args.opponent == "person":
            ret = runners.get("episode_return_mean")
            rets = {"defender": ret, "attacker": None if ret is None else -ret}
        row = {
            "iteration": i + 1,
            "env_steps": _find(r, "num_env_steps_sampled_lifetime"),
            "episodes": _find(r, "num_episodes_lifetime"),
            "wall_s": round(time.monotonic() - started, 1),
            "defender_return": rets.get("defender"),
            "attacker_return": rets.get("attacker"),
        }
        history.append(row)
        print(json.dumps(row), file=sys.stderr, flush=True)

    module = algo.get_module("defender" if args.opponent == "learned" else "default_policy")
    lib = os.path.join(args.out, "library")
    os.makedirs(lib, exist_ok=True)
    onnx_path = os.path.join(args.out, "rllib-defender.onnx")
    err = export_defender(module, onnx_path, "rllib-defender")
    from fencing.onnx import write_library

    write_library(lib, {"rllib-defender": onnx_path})
    record = {
        "command": " ".join([os.path.basename(sys.argv[0])] + (argv if argv is not None else sys.argv[1:])),
        "ray": ray.__version__, "torch": torch.__version__, "cluster": ray.cluster_resources(),
        "opponent": args.opponent, "iterations": args.iterations, "env_runners": args.env_runners, "envs_per_runner": args.envs_per_runner,
        "batch": args.batch, "hidden": args.hidden, "seed": args.seed,
        "wall_s": round(time.monotonic() - started, 1), "history": history,
        "export_max_abs_error": err, "onnx": onnx_path, "library": lib,
    }
    with open(os.path.join(args.out, "record.json"), "w") as f:
        json.dump(record, f, indent=1)
    print(f"exported {onnx_path} (largest difference from the RLlib module: {err:.2e}); library {lib}", file=sys.stderr)
    algo.stop()
    ray.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
