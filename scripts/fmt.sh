#!/usr/bin/env bash
# Formats every Rust file of the repo: `cargo fmt`, then rustfmt on each file of src/, for
# the system modules that their registry line in src/system/mod.rs declares through a macro
# (cargo fmt follows only `mod` items it can read without expanding macros, so it never
# sees them). `scripts/fmt.sh --check` changes nothing and fails on any difference; .ci/run
# runs it that way.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt "$@"
find src -name '*.rs' -print0 | sort -z | xargs -0 rustfmt --edition 2021 "$@"
