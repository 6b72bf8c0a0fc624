#!/usr/bin/env bash
# Runs the concurrency tests of the core under ThreadSanitizer (data races between the
# background planner, world-update senders, readers and the genetic algorithm's
# rayon workers). Needs a nightly toolchain with rust-src
#   (rustup toolchain install nightly && rustup component add rust-src --toolchain nightly):
# the standard library is rebuilt with the sanitizer (-Zbuild-std) so its own
# synchronisation is visible to it. Without nightly it says so and exits 0.
#   scripts/tsan.sh            the concurrency, background and world-update tests
#   scripts/tsan.sh TEST...    other integration test files of crates/apapf/tests
# The first run compiles std and every dependency with the sanitizer (several minutes
# on two cores; target/tsan is kept for the next run). Exit status: cargo test's.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
say() { printf '[tsan] %s\n' "$*" >&2; }
if ! rustup run nightly rustc --version >/dev/null 2>&1; then
    say "SKIPPED: no nightly Rust toolchain (rustup toolchain install nightly)"; exit 0
fi
if ! rustup component list --toolchain nightly --installed 2>/dev/null | grep -q '^rust-src'; then
    say "SKIPPED: nightly has no rust-src (rustup component add rust-src --toolchain nightly)"; exit 0
fi
tests=("$@")
[ ${#tests[@]} -gt 0 ] || tests=(concurrency background world_updates)
args=()
for t in "${tests[@]}"; do args+=(--test "$t"); done
host="$(rustc +nightly -vV | sed -n 's/^host: //p')"
cd "$ROOT"
# halt_on_error: the first race fails the run.
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 ${TSAN_OPTIONS:-}"
RUSTFLAGS="-Zsanitizer=thread ${RUSTFLAGS:-}" RUSTDOCFLAGS="-Zsanitizer=thread" CARGO_TARGET_DIR="$ROOT/target/tsan" \
    cargo +nightly test -Zbuild-std --target "$host" -p apapf "${args[@]}" -- --test-threads 2
