#!/usr/bin/env bash
# The rerun viewer the recordings are written for, in a virtual environment of its own:
# `rerun-sdk` pinned to the recorder's version (runtime/src/recorder.rs, RERUN_VERSION), with its
# anonymous usage analytics switched off (this machine's network is closed; the tests start the
# viewer many times). Prints the viewer binary's path, for FENCING_RERUN (runtime/tests/viewer.rs).
#
#   runtime/scripts/viewer-venv.sh [VENV_DIR]      # default: .venv/viewer in the repository
set -euo pipefail
cd "$(dirname "$0")/../.."
version="$(sed -n 's/^pub const RERUN_VERSION: &str = "\(.*\)";/\1/p' runtime/src/recorder.rs)"
[ -n "$version" ] || { echo "viewer-venv: RERUN_VERSION not found in runtime/src/recorder.rs" >&2; exit 1; }
venv="${1:-.venv/viewer}"
if ! "$venv/bin/rerun" --version 2>/dev/null | grep -q "rerun-cli $version "; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --disable-pip-version-check "rerun-sdk==$version" >&2
fi
"$venv/bin/rerun" analytics disable >/dev/null 2>&1 || true
echo "$(cd "$(dirname "$venv/bin/rerun")" && pwd)/rerun"
