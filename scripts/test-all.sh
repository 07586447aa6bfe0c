#!/usr/bin/env bash
# Runs every test of the project, as CI does. Needs Rust, Python ≥ 3.9 with pip; installs the
# rest (crates from crates.io, the Python package's dependencies from PyPI) into target/.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never

step() { printf '\n==> %s\n' "$*"; }

step "format"
cargo fmt --all --check

step "clippy (workspace, all targets, warnings are errors)"
cargo clippy --workspace --all-targets -- -D warnings

step "Rust tests (release: the closed-loop scenarios run 10 s of physics each)"
cargo test --release --workspace --exclude ahpf-py --exclude ahpf-py-ext

step "the plant tests again on layout C (the default is layout A; C stays selectable)"
AHPF_PLANT_LAYOUT=multibody cargo test --release -p ahpf-sim --test plant_static \
  --test plant_dynamic --test plant_sensors --test reference_plant

step "docs"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --workspace --exclude ahpf-py --exclude ahpf-py-ext

if [ -d firmware ]; then
  step "freestanding firmware loop (no_std, no libc, no allocator)"
  (cd firmware && cargo run --release --locked)
fi

if [ -x scripts/mcu.sh ]; then
  step "Cortex-M4F / Cortex-M7 under QEMU: the testbed's host tests, then the same 10 000-cycle loop on each MCU (installs its apt packages)"
  cargo test --release --locked --manifest-path crates/ahpf-testbed/Cargo.toml
  scripts/mcu.sh
fi

step "benchmarks, once each (smoke test; numbers come from full runs, never from tests)"
cargo bench --bench control_cycle --bench simulation -- --test

if [ -x crates/ahpf-ffi/ci.sh ]; then
  step "C ABI (crates/ahpf-ffi): header up to date, error paths, the S2 loop from C11 and C++17 bit for bit against Rust, then on Cortex-M4F/M7 under QEMU (installs its apt packages)"
  crates/ahpf-ffi/ci.sh
fi

if [ -f pyproject.toml ]; then
  step "Python package: pip install . into a fresh venv, then pytest"
  venv=target/venv-test
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet --upgrade pip
  # With the bindings' `live` feature, so the live-server test runs too (a default wheel
  # leaves it out to build faster: crates/ahpf-py/Cargo.toml).
  MATURIN_PEP517_ARGS="--features live" "$venv/bin/python" -m pip install --quiet ".[test]"
  (cd python/tests && "../../$venv/bin/python" -m pytest -q)
fi
