"""The ONNX round trip (issue 19): a network written with numpy and `onnx` (no PyTorch), its
metadata written by `fencing.onnx`, passes `fencing policy check`, and plays in `fencing
simulate` from a library folder `fencing.onnx.write_library` made."""

import json
import os
import subprocess

import numpy as np
import onnx
import pytest

from fencing import _fencing
from fencing.onnx import add_metadata, mlp_forward, mlp_model, write_library

FENCING = os.environ.get("FENCING_BIN", "target/debug/fencing")


def layers(seed):
    rng = np.random.default_rng(seed)
    sizes = [25, 32, 6]
    return [(rng.standard_normal((a, b)) / np.sqrt(a), 0.1 * rng.standard_normal(b)) for a, b in zip(sizes[:-1], sizes[1:])]


def fencing(*args):
    if not os.path.exists(FENCING):
        pytest.fail(f"the fencing binary is not at {FENCING} (FENCING_BIN; python/scripts/test.sh builds it)")
    return subprocess.run([FENCING, *args], capture_output=True, text=True)


def test_a_numpy_network_round_trips_through_the_runtime(tmp_path):
    net = layers(4)
    path = tmp_path / "mine.onnx"
    onnx.save(mlp_model(net, role="defender", name="mine"), path)

    check = fencing("policy", "check", str(path), "--json")
    assert check.returncode == 0, check.stderr
    meta = json.loads(check.stdout)
    assert meta["name"] == "mine" and meta["role"] == "defender", meta

    lib = tmp_path / "lib"
    write_library(str(lib), {"mine": str(path)})
    sim = fencing("simulate", "--library", str(lib), "--defender", "mine", "--attacker", "stab", "--games", "1", "--seed", "1", "--json")
    assert sim.returncode == 0, sim.stderr
    report = json.loads(sim.stdout)
    text = json.dumps(report)
    assert '"mine"' in text, "the game names its defender"
    # The runtime computes the numpy network's actions: the file, loaded from the library
    # folder as the game loads it, on observations spread over and beyond v1's range.
    policy = _fencing.LibraryPolicy("mine", "defender", library=str(lib))
    rng = np.random.default_rng(9)
    for obs in [np.zeros(25, np.float32), np.linspace(-1, 1, 25, dtype=np.float32), *rng.uniform(-2, 2, (8, 25)).astype(np.float32)]:
        want = mlp_forward(net, obs)
        got = np.asarray(policy.act(obs.tolist()), dtype=np.float32)
        np.testing.assert_allclose(got, want, atol=1e-5)


def test_the_contract_is_enforced_on_both_sides(tmp_path):
    net = layers(5)
    with pytest.raises(ValueError, match="role"):
        mlp_model(net, role="referee", name="x")
    with pytest.raises(ValueError, match="maps 25 to 6"):
        mlp_model([(np.zeros((24, 6)), np.zeros(6))], role="defender", name="x")
    # A file without the metadata is refused by the runtime, with the reason.
    model = mlp_model(net, role="attacker", name="bare")
    del model.metadata_props[:]
    bare = tmp_path / "bare.onnx"
    onnx.save(model, bare)
    check = fencing("policy", "check", str(bare))
    assert check.returncode != 0
    assert "fencing." in check.stderr, check.stderr
    # add_metadata restores it (as a torch.onnx.export user would call it).
    onnx.save(add_metadata(onnx.load(bare), role="attacker", name="bare"), bare)
    assert fencing("policy", "check", str(bare)).returncode == 0


PROTOCOL = """
name = "python-policy"
description = "One section against a defender written in Python, one against the heuristic."

[baseline]
sit_s = 10.0
walk_s = 10.0

[familiarisation]
duration_s = 5.0

[practice]
games = 0
speed_scale = 0.5

[[sections]]
name = "mine"
policy = "mine"
games = 1
break_s = 1.0

[[sections]]
name = "heuristic"
policy = "heuristic"
games = 1
break_s = 1.0
questionnaires = ["pairwise-comparison"]

[testing]
strategies = ["person"]
"""


def test_a_numpy_network_defends_in_a_study_session(tmp_path):
    path = tmp_path / "mine.onnx"
    onnx.save(mlp_model(layers(6), role="defender", name="mine"), path)
    lib = tmp_path / "lib"
    write_library(str(lib), {"mine": str(path)})
    protocol = tmp_path / "protocol.toml"
    protocol.write_text(PROTOCOL)
    db = tmp_path / "study.sqlite"
    run = fencing("session", "--synthetic", "--protocol", str(protocol), "--library", str(lib), "--db", str(db), "--participant", "P001", "--seed", "3", "--json")
    assert run.returncode == 0, run.stderr
    report = json.loads(run.stdout)
    assert report["games_completed"] == 2, report
    # The store says which policy each game was played against.
    import sqlite3

    with sqlite3.connect(db) as con:
        policies = sorted(row[0] for row in con.execute("SELECT policy FROM games"))
    assert policies == ["heuristic", "mine"], policies
    # Without the library the protocol's policy is not found, and the error names it.
    missing = fencing("session", "--synthetic", "--protocol", str(protocol), "--db", str(tmp_path / "other.sqlite"))
    assert missing.returncode != 0 and "mine" in missing.stderr, missing.stderr
