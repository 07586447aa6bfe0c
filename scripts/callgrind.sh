#!/usr/bin/env bash
# Instruction count of one AHPF control cycle, deterministic, from valgrind's callgrind.
#
#   scripts/callgrind.sh [N] [tuned|paper|consistent|full-wrench]     (default N = 1000, tuned)
#
# Builds `examples/cycles.rs` in release (debug line tables on), runs it under callgrind
# with N and with 0 cycles (same setup: a recorded S2 contact window, see the example's doc)
# and prints (Ir(N) − Ir(0)) / N per scalar type. As a cross-check it also counts only the
# instructions inside `Controller::step` (callgrind's --toggle-collect; the setup's closed
# loop steps too, so again the N and 0 runs are subtracted); that one excludes the replay
# loop's own few instructions. Set SCHEMES="ahpf chpf" to add CHPF.
# Needs valgrind. Output files go to $OUT (default target-bench/callgrind).
set -euo pipefail
cd "$(dirname "$0")/.."
N="${1:-1000}"
PRESET="${2:-tuned}"
SCHEMES="${SCHEMES:-ahpf}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target-bench}"
OUT="${OUT:-$CARGO_TARGET_DIR/callgrind}"
mkdir -p "$OUT"
cargo build --release --example cycles --quiet
BIN="$CARGO_TARGET_DIR/release/examples/cycles"

# Total instructions ("summary:" / "totals:" line) of a callgrind output file.
ir() { awk '/^(summary|totals):/ {print $2; exit}' "$1"; }

printf '%-12s %14s %14s %12s %14s\n' "cycle" "Ir(N)" "Ir(0)" "Ir/cycle" "Ir/step only"
for scheme in $SCHEMES; do
  for ty in f64 f32; do
    tag="$scheme-$ty-$PRESET"
    for n in 0 "$N"; do
      valgrind --tool=callgrind --callgrind-out-file="$OUT/$tag-$n.out" \
        "$BIN" "$n" "$ty" "$scheme" "$PRESET" >/dev/null 2>"$OUT/$tag-$n.log"
      valgrind --tool=callgrind --callgrind-out-file="$OUT/$tag-step-$n.out" \
        --toggle-collect='*Controller*step*' \
        "$BIN" "$n" "$ty" "$scheme" "$PRESET" >/dev/null 2>"$OUT/$tag-step-$n.log"
    done
    a=$(ir "$OUT/$tag-$N.out"); b=$(ir "$OUT/$tag-0.out")
    sa=$(ir "$OUT/$tag-step-$N.out"); sb=$(ir "$OUT/$tag-step-0.out")
    printf '%-12s %14d %14d %12d %14d\n' "$scheme/$ty" "$a" "$b" $(( (a - b) / N )) $(( (sa - sb) / N ))
  done
done
echo "Profile (only Controller::step counted; the N-cycle run includes the setup's steps,"
echo "so the percentages are those of one step): callgrind_annotate --inclusive=yes $OUT/ahpf-f64-$PRESET-step-$N.out"
