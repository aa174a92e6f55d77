#!/usr/bin/env bash
# The two checks of system identification without a real robot (README, "System
# identification"): identifiability on recordings the runtime's own plant made with known,
# perturbed parameters, and the fit across engines on recordings MuJoCo made.
#
#   runtime/scripts/sysid_checks.sh [identifiability|mujoco|both] [OUT]
#
# OUT (default runs/sysid-checks) gets, per check, the excitations, the recordings (fit/ and
# held-out/), the fitted parameters and the fit's folder (record, fit.json, figures). A rerun
# resumes each fit from its record. The MuJoCo check needs .venv with the mujoco package
# (python3 -m venv .venv && .venv/bin/pip install -r runtime/scripts/requirements-mujoco.txt).
set -euo pipefail
cd "$(dirname "$0")/../.."
WHICH=${1:-both}
OUT=${2:-runs/sysid-checks}
FENCING=${FENCING:-target/release/fencing}
[ -x "$FENCING" ] || cargo build --release --locked -p fencing-runtime
# Measurement noise of the stand-in robot: joint encoders 1e-4 rad and 1e-3 rad/s, the bat's
# pose (e.g. motion capture) 0.5 mm and 2 mrad per coordinate.
NOISE=(--noise-joint-rad 1e-4 --noise-joint-velocity-radps 1e-3 --noise-bat-m 5e-4 --noise-bat-rad 2e-3)

record_set() { # DIR HARDWARE PARAMS [EXTRA...]
  local dir=$1 hw=$2 params=$3; shift 3
  mkdir -p "$dir/excitations" "$dir/fit" "$dir/held-out"
  for s in 1 2 3 4; do
    local e="$dir/excitations/excitation-$s.csv"
    [ -f "$e" ] || "$FENCING" sysid excite --seed "$s" --duration-s 10 --out "$e"
    local where=fit; [ "$s" = 4 ] && where=held-out
    local r="$dir/$where/recording-$s.csv"
    [ -f "$r" ] || "$FENCING" sysid record --hardware "$hw" --commands "$e" --out "$r" --arm-params "$params" "${NOISE[@]}" --noise-seed "$s" "$@"
  done
}

if [ "$WHICH" = identifiability ] || [ "$WHICH" = both ]; then
  d="$OUT/identifiability"
  mkdir -p "$d"
  cp runtime/calibration/sysid/identifiability-truth.toml "$d/truth.toml"
  record_set "$d" sim "$d/truth.toml"
  "$FENCING" sysid fit --recordings "$d/fit" --held-out "$d/held-out" --truth "$d/truth.toml" --out "$d/fitted.toml" --work "$d/fit-run" --seed 1
fi

if [ "$WHICH" = mujoco ] || [ "$WHICH" = both ]; then
  d="$OUT/mujoco"
  mkdir -p "$d"
  cp runtime/calibration/sysid/mujoco-truth.toml "$d/truth.toml"
  record_set "$d" mujoco "$d/truth.toml" --python "${PYTHON:-.venv/bin/python}"
  "$FENCING" sysid fit --recordings "$d/fit" --held-out "$d/held-out" --truth "$d/truth.toml" --out "$d/fitted.toml" --work "$d/fit-run" --seed 1
fi
