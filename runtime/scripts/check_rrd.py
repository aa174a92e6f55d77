"""Open a `fencing` recording with the rerun viewer's own Python package and print what it holds.

    pip install rerun-sdk==0.24.1      # the version the runtime writes (runtime/src/recorder.rs)
    python runtime/scripts/check_rrd.py RECORDING.rrd [SUMMARY.json]

Prints the entity paths, the number of ticks on the `loop_tick` timeline and the last value of
`score/total`. With the JSON summary of `fencing simulate --json` (or `fencing play`), checks
that the recording has one row per loop tick and ends at the game's score; exits 1 if not.
Not run by CI (CI has no Python rerun); it is how the README's claims were checked by hand.
"""

import json
import sys

import rerun as rr


def main() -> int:
    path = sys.argv[1]
    recording = rr.dataframe.load_recording(path)
    schema = recording.schema()
    entities = sorted({c.entity_path for c in schema.component_columns()})
    print(f"{path}: {len(entities)} entities")
    for e in entities:
        print("  ", e)
    view = recording.view(index="loop_tick", contents="/score/total")
    table = view.select().read_all()
    column = [c for c in table.column_names if c.startswith("/score/total:")][0]
    scores = [v[0] for v in table.column(column).to_pylist() if v is not None]
    ticks = table.column("loop_tick").to_pylist()
    print(f"loop ticks: {len(ticks)} ({ticks[0]}..{ticks[-1]}), last score/total: {scores[-1]}")
    if len(sys.argv) > 2:
        summary = json.load(open(sys.argv[2]))
        game = summary["games"][0] if "games" in summary else summary["game"]
        ok = len(ticks) == game["loop_ticks"] and scores[-1] == game["score"]["total"]
        print("matches the summary" if ok else f"does not match the summary: {game['loop_ticks']} ticks, score {game['score']['total']}")
        return 0 if ok else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
