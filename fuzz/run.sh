#!/usr/bin/env bash
# Run fuzz targets with libFuzzer (cargo-fuzz), each for SECONDS, and print one JSON line per
# target: executions, rate, corpus grown, crashes.
#
#   fuzz/run.sh [SECONDS] [TARGET...]      # default: 600 s each, every target
#   fuzz/run.sh 5                          # CI's smoke run: 5 s each
#
# Needs cargo-fuzz (installed from crates.io if missing) and a toolchain that takes libFuzzer's
# flags: nightly if rustup has it; otherwise the stable toolchain with RUSTC_BOOTSTRAP=1 (the
# flags used, sancov passes and `--cfg fuzzing`, need no sanitizer runtime), so that CI needs
# nothing it cannot fetch from the registries.
#
# libFuzzer's seed is $FUZZ_SEED (default 1), printed with the figures: a run is repeatable.
#
# Built without a sanitizer (-s none) and with debug assertions and overflow checks (-a): the
# readers are safe Rust, so AddressSanitizer could only find faults in unsafe code, of which
# the fuzzed paths have one bounded read (fuzz/src/lib.rs) while it would slow every execution
# about 2x and need a second instrumented build; what the targets look for is panics (overflow,
# indexing, failed invariants), hangs (-timeout) and runaway memory (-rss_limit_mb). The
# workspace's release profile is used without LTO (link time of ten binaries).
#
# The grown corpus goes to $FUZZ_WORK/<target> (default target/fuzz-corpus, not committed); the
# committed seeds (fuzz/corpus/<target>) are read, never written. A crash's input is written to
# fuzz/artifacts/<target>/; the script exits 1 if any target crashed. Copy a crash's input to
# fuzz/regressions/<target>/ once it is fixed: `cargo test -p fencing-fuzz` replays it.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-600}
shift || true
if cargo +nightly --version >/dev/null 2>&1; then
  toolchain=nightly
  fuzz() { cargo +nightly fuzz "$@"; }
else
  toolchain="$(rustc --version | cut -d' ' -f2) with RUSTC_BOOTSTRAP=1"
  fuzz() { RUSTC_BOOTSTRAP=1 cargo fuzz "$@"; }
fi
if ! cargo fuzz --version >/dev/null 2>&1; then cargo install cargo-fuzz --locked --quiet; fi
seed=${FUZZ_SEED:-1}
targets=("$@")
if [[ ${#targets[@]} -eq 0 ]]; then mapfile -t targets < <(fuzz list); fi
work=${FUZZ_WORK:-target/fuzz-corpus}
# FUZZ_OPT_LEVEL (default 3): .ci/run's smoke run builds at 0. The instrumented build is most of
# CI's fuzz step (cold, measured with the ten 5 s runs: 5 min 43 s at 0, 11 min 17 s at 1; about
# 17 min at 3, read off a cold CI log), and five seconds of fuzzing need the build more than speed
# (at 0 the slowest target still runs 7 executions a second through its corpus).
export CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16 CARGO_PROFILE_RELEASE_DEBUG=false
export CARGO_PROFILE_RELEASE_OPT_LEVEL="${FUZZ_OPT_LEVEL:-3}"
flags=(--features libfuzzer -s none -a -O)
echo "fuzz/run.sh: ${#targets[@]} targets, ${secs} s each, seed $seed, toolchain $toolchain" >&2
fuzz build "${flags[@]}" >&2
status=0
for t in "${targets[@]}"; do
  mkdir -p "$work/$t" "fuzz/artifacts/$t"
  log="$work/$t.log"
  before=$(find "fuzz/artifacts/$t" -type f | wc -l)
  set +e
  fuzz run "${flags[@]}" "$t" "$work/$t" "fuzz/corpus/$t" -- \
    -max_total_time="$secs" -seed="$seed" -timeout=10 -rss_limit_mb=4096 -max_len=65536 -print_final_stats=1 >"$log" 2>&1
  rc=$?
  set -e
  crashes=$(( $(find "fuzz/artifacts/$t" -type f | wc -l) - before ))
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  corpus=$(find "$work/$t" -type f | wc -l)
  echo "{\"target\":\"$t\",\"seconds\":$secs,\"seed\":$seed,\"executions\":${execs:-0},\"executions_per_s\":${rate:-0},\"corpus\":$corpus,\"crashes\":$crashes,\"exit\":$rc}"
  if [[ $rc -ne 0 || $crashes -gt 0 ]]; then status=1; tail -n 30 "$log" >&2; fi
done
exit $status
