#!/usr/bin/env bash
# The Python package's checks, run by .ci/run after `cargo test --release` (which builds
# target/release/dad, the binary the tests compare against): rustfmt and clippy on the
# bindings, then `pip install ./python[test]` into a fresh virtual environment (maturin from
# the package registry builds the extension) and its pytest suite. pytest exits 5 when it
# collects no test, so an empty run fails.
# Usage: python/ci.sh [VENV]   (default .ci/venv, recreated)
set -euo pipefail
cd "$(dirname "$0")/.."
venv=$(realpath -m "${1:-.ci/venv}")
cargo fmt --manifest-path python/Cargo.toml --check
cargo clippy --manifest-path python/Cargo.toml --all-targets -- -D warnings
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --upgrade pip
"$venv/bin/pip" install --quiet "./python[test]"
# From the repository root, so `import dad` is the installed package, not python/dad/.
"$venv/bin/python" -m pytest -q -p no:cacheprovider python/tests
