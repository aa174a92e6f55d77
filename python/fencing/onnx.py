"""ONNX policies for the runtime, from Python: the contract's metadata, a numpy MLP, a library.

The contract (shared/DESIGN.md, ``policies/src/onnx.rs``): one float32 input named ``obs`` of
shape [1, 25] (observation v1), one float32 output named ``action`` of shape [1, 6] (action
v1, in [-1, 1]: end the network with a tanh), and the metadata ``fencing.observation_version``,
``fencing.action_version``, ``fencing.role``, ``fencing.observation_scale`` (the 25 scales, JSON)
and ``fencing.name``. A file that does not match is refused when it is loaded
(``fencing policy check FILE`` says why).

From PyTorch::

    torch.onnx.export(net, torch.zeros(1, 25), "mine.onnx",
                      input_names=["obs"], output_names=["action"], opset_version=13)
    import onnx
    from fencing.onnx import add_metadata
    model = add_metadata(onnx.load("mine.onnx"), role="defender", name="mine")
    onnx.save(model, "mine.onnx")

then ``write_library("lib", {"mine": "mine.onnx"})`` and ``fencing simulate --library lib
--defender mine --attacker person``. Needs the ``onnx`` package (``pip install onnx``), which the
environments themselves do not.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil

import numpy as np

OBSERVATION_VERSION = "fencing-observation-v1"
ACTION_VERSION = "fencing-action-v1"
OBSERVATION_LEN = 25
ACTION_LEN = 6
# Observation v1's scales (raw = scaled x scale): positions in 1 m, velocities in 5 m/s, time 1.
OBSERVATION_SCALES = [1.0] * 6 + [5.0] * 6 + [1.0] * 6 + [5.0] * 6 + [1.0]
ROLES = ("defender", "attacker")


def add_metadata(model, role: str, name: str, producer: str | None = None):
    """Write the contract's metadata onto an ``onnx.ModelProto`` (replacing any ``fencing.*`` keys
    already there) and return it. ``role`` is "defender" or "attacker"."""
    if role not in ROLES:
        raise ValueError(f"role {role!r}: expected one of {ROLES}")
    if not name or any(c.isspace() for c in name):
        raise ValueError(f"name {name!r}: a library name has no spaces")
    keep = [p for p in model.metadata_props if not p.key.startswith("fencing.")]
    del model.metadata_props[:]
    for p in keep:
        model.metadata_props.add(key=p.key, value=p.value)
    meta = {
        "fencing.observation_version": OBSERVATION_VERSION,
        "fencing.action_version": ACTION_VERSION,
        "fencing.role": role,
        "fencing.observation_scale": json.dumps(OBSERVATION_SCALES),
        "fencing.name": name,
    }
    for k, v in meta.items():
        model.metadata_props.add(key=k, value=v)
    if producer is not None:
        model.producer_name = producer
    return model


def mlp_model(layers, role: str, name: str):
    """An MLP policy from numpy weights: ``layers`` is a list of (W, b) with W of shape
    (inputs, outputs), tanh after every layer (so the action is in [-1, 1]), 25 inputs first and
    6 outputs last. Returns the ``onnx.ModelProto`` with the contract's names, shapes and
    metadata."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    if not layers:
        raise ValueError("an MLP needs at least one layer")
    sizes = [np.asarray(layers[0][0]).shape[0]] + [np.asarray(w).shape[1] for w, _ in layers]
    if sizes[0] != OBSERVATION_LEN or sizes[-1] != ACTION_LEN:
        raise ValueError(f"an MLP policy maps {OBSERVATION_LEN} to {ACTION_LEN}, this one {sizes[0]} to {sizes[-1]}")
    nodes, inits, prev = [], [], "obs"
    for i, (w, b) in enumerate(layers):
        w = np.asarray(w, dtype=np.float32)
        b = np.asarray(b, dtype=np.float32).reshape(-1)
        if w.ndim != 2 or w.shape[0] != sizes[i] or b.shape != (w.shape[1],):
            raise ValueError(f"layer {i}: W {w.shape} and b {b.shape} do not chain")
        inits += [numpy_helper.from_array(w, f"W{i}"), numpy_helper.from_array(b, f"B{i}")]
        nodes.append(helper.make_node("Gemm", [prev, f"W{i}", f"B{i}"], [f"z{i}"]))
        out = "action" if i == len(layers) - 1 else f"h{i}"
        nodes.append(helper.make_node("Tanh", [f"z{i}"], [out]))
        prev = out
    graph = helper.make_graph(
        nodes,
        name,
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, [1, OBSERVATION_LEN])],
        [helper.make_tensor_value_info("action", TensorProto.FLOAT, [1, ACTION_LEN])],
        inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)], producer_name="fencing.onnx.mlp_model")
    model.ir_version = 8
    onnx.checker.check_model(model)
    return add_metadata(model, role, name)


def mlp_forward(layers, obs):
    """The same MLP in numpy, for checking what the runtime computes."""
    h = np.asarray(obs, dtype=np.float32).reshape(1, -1)
    for w, b in layers:
        h = np.tanh(h @ np.asarray(w, dtype=np.float32) + np.asarray(b, dtype=np.float32))
    return h.reshape(-1)


_BUILTINS = [
    ("heuristic", "defender"), ("heuristic-as-printed", "defender"),
    ("stab", "attacker"), ("slash", "attacker"), ("feint", "attacker"), ("evasive", "attacker"),
    ("idle", "attacker"), ("random", "attacker"), ("person", "attacker"),
]


def write_library(folder: str, policies: dict[str, str], roles: dict[str, str] | None = None) -> str:
    """A policy library folder: the builtin policies, and each ONNX file of ``policies`` (name ->
    path) copied in with its sha256, so that ``fencing simulate --library FOLDER`` and a study
    protocol can name them. The role is read from each file's metadata unless ``roles`` gives it.
    Returns the manifest's path."""
    import onnx

    os.makedirs(folder, exist_ok=True)
    lines = ["# Written by fencing.onnx.write_library.", ""]
    for name, role in _BUILTINS:
        lines += ["[[policy]]", f'name = "{name}"', f'role = "{role}"', 'kind = "builtin"',
                  'style = "builtin"', 'provenance = "fencing-policies"', ""]
    for name, path in policies.items():
        meta = {p.key: p.value for p in onnx.load(path).metadata_props}
        role = (roles or {}).get(name) or meta.get("fencing.role")
        if role not in ROLES:
            raise ValueError(f"{path}: no role (write it with add_metadata, or give roles[{name!r}])")
        file = f"{name}.onnx"
        shutil.copyfile(path, os.path.join(folder, file))
        with open(os.path.join(folder, file), "rb") as f:
            digest = hashlib.sha256(f.read()).hexdigest()
        lines += ["[[policy]]", f'name = "{name}"', f'role = "{role}"', 'kind = "onnx"', f'file = "{file}"',
                  f'sha256 = "{digest}"', 'style = "written from Python"', 'provenance = "fencing.onnx.write_library"', ""]
    manifest = os.path.join(folder, "manifest.toml")
    with open(manifest, "w") as f:
        f.write("\n".join(lines))
    return manifest
