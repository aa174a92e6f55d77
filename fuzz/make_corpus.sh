#!/usr/bin/env bash
# Write the fuzz targets' seed corpus (fuzz/corpus/<target>/) from the project's own outputs:
# a recorded game, a tracker recording, a system-identification recording, a synthetic study
# session's export, the shipped protocols, configurations and policies. Small pieces of each
# (a few dozen rows), because libFuzzer mutates better and faster on small inputs.
#
#   fuzz/make_corpus.sh            # uses `cargo run --release -p fencing-runtime --bin fencing`
#   FENCING=target/release/fencing fuzz/make_corpus.sh
#
# The corpus is committed; run this again only when an input format changes.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ -n "${FENCING:-}" ]]; then fencing=("$FENCING"); else fencing=(cargo run -q --release -p fencing-runtime --bin fencing --); fi
out=fuzz/corpus
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
rm -rf "$out"
for t in frame_csv tracker_csv sysid_csv export_csv protocol_toml config_toml heart_rate_packet onnx_policy web_body ipc_payload; do mkdir -p "$out/$t"; done
crlf() { sed 's/$/\r/' "$1" > "$2"; }

# Frames: the example recording's first 40 ticks, as LF and as CRLF, and the header alone.
head -n 41 runtime/examples/scripted-game.csv > "$out/frame_csv/game-40-ticks.csv"
crlf "$out/frame_csv/game-40-ticks.csv" "$out/frame_csv/game-40-ticks-crlf.csv"
head -n 1 runtime/examples/scripted-game.csv > "$out/frame_csv/header-only.csv"

# Tracker samples: 0.2 s of a person model's bat at 250 Hz.
"${fencing[@]}" tracker --strategy person --seed 1 --duration 0.2 --simulated-clock --record "$work/samples.csv" >/dev/null
head -n 41 "$work/samples.csv" > "$out/tracker_csv/person-40.csv"
crlf "$out/tracker_csv/person-40.csv" "$out/tracker_csv/person-40-crlf.csv"

# A system-identification recording: a 1 s excitation played on the simulated arm.
"${fencing[@]}" sysid excite --out "$work/excitation.csv" --duration-s 1 --seed 1 >/dev/null
"${fencing[@]}" sysid record --commands "$work/excitation.csv" --out "$work/recording.csv" >/dev/null
head -n 31 "$work/recording.csv" > "$out/sysid_csv/recording-30.csv"

# An export: a synthetic participant's demo session; games and answers whole, frames cut.
"${fencing[@]}" session --synthetic --participant P01 --db "$work/s.sqlite" --seed 3 >/dev/null 2>&1
"${fencing[@]}" export --db "$work/s.sqlite" --out "$work/export" >/dev/null
sep=$'\n==> ' # fencing_fuzz::FILE_SEPARATOR
{ cat "$work/export/games.csv"; printf '%s' "$sep"; cat "$work/export/answers.csv"; printf '%s' "$sep"; head -n 21 "$work/export/frames.csv"; } > "$out/export_csv/demo-session.txt"
{ cat "$work/export/games.csv"; printf '%s' "$sep"; head -n 8 "$work/export/answers.csv"; printf '%s' "$sep"; head -n 1 "$work/export/frames.csv"; } > "$out/export_csv/demo-no-frames.txt"

# Protocols.
cp study/protocols/*.toml "$out/protocol_toml/"

# Configurations: the selector byte (0 arena, 1 rules, 2 arm parameters, 3 person population,
# 4 participant population, 5 policy library manifest), then the file. Arena and rules are Arena::default() and
# Rules::default() as TOML (fuzz/seeds/).
cat_with() { printf "\\x$(printf %02x "$1")"; cat "$2"; }
cat_with 0 fuzz/seeds/arena.toml > "$out/config_toml/arena.toml"
cat_with 1 fuzz/seeds/rules.toml > "$out/config_toml/rules.toml"
cat_with 2 runtime/calibration/sysid/mujoco/fitted.toml > "$out/config_toml/arm-params.toml"
cat_with 3 policies/library/person-population.toml > "$out/config_toml/person-population.toml"
cat_with 4 study/calibration/participant-population.toml > "$out/config_toml/participant-population.toml"
cat_with 5 policies/library/manifest.toml > "$out/config_toml/library-manifest.toml"

# Heart-rate packets: uint8 rate; uint16 rate with contact; energy and two RR intervals.
printf '\x00\x48' > "$out/heart_rate_packet/uint8.bin"
printf '\x07\x50\x00' > "$out/heart_rate_packet/uint16-contact.bin"
printf '\x1e\x5a\x10\x00\x00\x04\x10\x04' > "$out/heart_rate_packet/energy-rr.bin"

# ONNX: the contract's fixtures (valid and each kind of refusal) and a shipped policy.
for f in valid_defender valid_attacker nan_output missing_role wrong_input_name wrong_input_shape wrong_output_shape wrong_scale wrong_observation_version truncated; do
  cp "policies/fixtures/onnx/$f.onnx" "$out/onnx_policy/"
done
cp policies/library/warm-start.onnx "$out/onnx_policy/"

# Web bodies: the selector byte (0 form, 1 JSON answer submission, 2 JSON console command).
printf '\x00_questionnaire=section-2%%2Ftam&tam.pu=5&tam.peou=4&tam.att=5&tam.itu=3&tam.penj=5&tam.de=2&tam.ie=4' > "$out/web_body/form-tam.txt"
printf '\x00_questionnaire=section-2%%2Fadjective-checklist&adjectives=exciting&adjectives=others&adjectives.other=tiring' > "$out/web_body/form-checklist.txt"
printf '\x01{"questionnaire_id":"section-2/tam","answers":{"tam.pu":["5"],"tam.peou":["4"],"tam.att":["5"],"tam.itu":["3"],"tam.penj":["5"],"tam.de":["2"],"tam.ie":["4"]}}' > "$out/web_body/json-answers.txt"
printf '\x02{"command":"repeat_game","reason":"the bat slipped"}' > "$out/web_body/json-command.txt"

# iceoryx2 payloads as they sit in shared memory (native byte order, #[repr(C)]).
python3 - "$out/ipc_payload" <<'PY'
import struct, sys
d = sys.argv[1]
# TrackerSample: timestamp_ns, sequence, position_m[3], orientation_xyzw[4], validity_code, padding.
samples = b"".join(struct.pack("=QQ3d4dII", 1_000_000_000 + k * 4_000_000, k, 0.5 + 0.01 * k, -0.1, 1.1, 0.0, 0.0, 0.0, 1.0, 200, 0) for k in range(8))
open(f"{d}/tracker-samples.bin", "wb").write(b"\x00" + samples)
# HeartRateNotification: timestamp_ns, sequence, len, reserved, bytes[32].
def hr(seq, value):
    return struct.pack("=QQII", 2_000_000_000 + seq * 1_000_000_000, seq, len(value), 0) + value.ljust(32, b"\0")
open(f"{d}/heart-rate.bin", "wb").write(b"\x01" + hr(0, b"\x00\x48") + hr(1, b"\x1e\x5a\x10\x00\x00\x04\x10\x04"))
PY
find "$out" -type f | wc -l | xargs echo "seed inputs written:"
