#!/usr/bin/env bash
# The Python environments' tests (issue 19): a virtual environment with the pinned packages
# (.venv/python), the extension built into it by maturin in the profile the Rust tests use (dev,
# sharing CARGO_TARGET_DIR, so the workspace's crates are not built twice), then pytest.
set -euo pipefail
cd "$(dirname "$0")/../.."
VENV="${FENCING_PY_VENV:-.venv/python}"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
"$VENV/bin/pip" install -q --disable-pip-version-check -r python/requirements-test.txt
VIRTUAL_ENV="$(cd "$VENV" && pwd)" PATH="$(cd "$VENV" && pwd)/bin:$PATH" \
  "$VENV/bin/maturin" develop --quiet --manifest-path python/Cargo.toml --locked
# The ONNX round trip runs the fencing binary: built as the workspace's tests build it, by the
# same command, so with the same features (dev-dependencies included) and fresh after `cargo test
# --workspace`. (`cargo build --workspace --bins` resolves features without the dev-dependencies
# and compiled nalgebra, parry, rapier and the runtime again: 4 minutes of a cold `.ci/run`.)
cargo test --quiet --locked --workspace --no-run
FENCING_BIN="$(cd "${CARGO_TARGET_DIR:-target}" && pwd)/debug/fencing" \
  "$VENV/bin/python" -m pytest -q python/tests "$@"
