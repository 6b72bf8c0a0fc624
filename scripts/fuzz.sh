#!/usr/bin/env bash
# Runs the cargo-fuzz targets in fuzz/ (libFuzzer) for a given time each.
#   scripts/fuzz.sh --all SECONDS      every target, SECONDS each (CI: 5; recorded runs: 600)
#   scripts/fuzz.sh TARGET SECONDS     one target
#   scripts/fuzz.sh --list             the target names
# Each run starts from the committed seeds in fuzz/corpus/TARGET/ (new inputs libFuzzer
# finds are added there but not committed) and ends with one summary line
#   fuzz TARGET: N executions in S s, crashes: K
# A crash stops the run with exit 1 and leaves the input in fuzz/artifacts/TARGET/.
# Needs a nightly toolchain (rustup toolchain install nightly): without one it says so
# and exits 0, so CI on a stable-only machine skips fuzzing instead of failing.
# Installs cargo-fuzz (cargo install cargo-fuzz --locked) when it is missing.
# Environment: FUZZ_RSS_MB (libFuzzer memory limit per input, default 2048).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
FUZZ="$ROOT/fuzz"
say() { printf '[fuzz] %s\n' "$*" >&2; }
targets() { sed -n 's/^name = "\([a-z_]*\)"$/\1/p' "$FUZZ/Cargo.toml" | grep -v '^apapf-fuzz$'; }

usage() { sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; }

case "${1:-}" in
    --list) targets; exit 0 ;;
    "" | -h | --help) usage; exit 0 ;;
esac
which="$1"
seconds="${2:-60}"
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
    say "SECONDS must be a whole number >= 1, got '$seconds'"; exit 2
fi
if [ "$which" = "--all" ]; then
    mapfile -t run < <(targets)
elif targets | grep -qx "$which"; then
    run=("$which")
else
    say "unknown target '$which' (known: $(targets | tr '\n' ' '))"; exit 2
fi

if ! command -v rustup >/dev/null 2>&1 || ! rustup run nightly rustc --version >/dev/null 2>&1; then
    say "SKIPPED: no nightly Rust toolchain (cargo-fuzz needs one: rustup toolchain install nightly)"
    exit 0
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
    say "installing cargo-fuzz (cargo install cargo-fuzz --locked, about 1-2 minutes)"
    cargo install cargo-fuzz --locked
fi

cd "$FUZZ"
say "building ${#run[@]} target(s) (nightly, release, address sanitizer)"
for t in "${run[@]}"; do
    cargo +nightly fuzz build "$t" >&2
done
status=0
for t in "${run[@]}"; do
    mkdir -p "corpus/$t" "artifacts/$t"
    log="$(mktemp)"
    set +e
    # -rss_limit_mb: an input that makes the parser allocate without bound is a finding.
    cargo +nightly fuzz run "$t" "corpus/$t" -- \
        -max_total_time="$seconds" -rss_limit_mb="${FUZZ_RSS_MB:-2048}" -print_final_stats=1 >"$log" 2>&1
    rc=$?
    set -e
    runs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)"
    took="$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log" | tail -1)"
    crashes="$(find "artifacts/$t" -type f | wc -l)"
    echo "fuzz $t: ${runs:-?} executions in ${took:-$seconds} s, crashes: $crashes"
    if [ "$rc" -ne 0 ]; then
        say "$t FAILED (exit $rc); last lines of its log ($log):"
        tail -40 "$log" >&2
        status=1
    else
        rm -f "$log"
    fi
done
exit "$status"
