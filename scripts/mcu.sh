#!/usr/bin/env bash
# Builds mcu/ (the ahpf-testbed S2 closed loop on a Cortex-M) for three variants, runs each
# under QEMU with exact instruction counting, fails if any run fails, and prints a table:
# instructions per AHPF control cycle, flash and RAM sizes, stack high-water marks. Each run
# drives two laws: the tuned paper law (10 000 S2 cycles) and the default law (its 10 000-step
# tare, then 10 000 S2 cycles), the default law against the variant's instruction budget
# (mcu/src/main.rs `budget`, docs/mcu.md "Deadlines"): a missed enforced budget fails the run.
#
#   scripts/mcu.sh                 # all three variants
#   MCU_VARIANTS="m4-f32" scripts/mcu.sh
#
# Needs Debian 12 (bookworm) packages, installed here if missing (as root, or through sudo):
# rustc-web + cargo-web (rustc/cargo 1.96 with the ARM backend), rust-web-src (the library
# source `-Z build-std` compiles `core` from), libstd-rust-web-dev, lld-22 (Debian's rust-lld
# points at it), rust-web-llvm (rust-lld itself, in current rustc-web builds),
# qemu-system-arm (MPS2 boards). See docs/mcu.md.
#
# Environment: MCU_TARGET_BASE (default target/mcu): cargo target dirs are $MCU_TARGET_BASE-m4
# and $MCU_TARGET_BASE-m7 (one per CPU: changing target-cpu rebuilds `core` and every
# dependency). MCU_TIMEOUT_S (default 1800): per QEMU run.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
export DEBIAN_FRONTEND=noninteractive

step() { printf '\n--> %s\n' "$*"; }

# ---- Toolchain (apt). -------------------------------------------------------------------
packages=(rustc-web cargo-web rust-web-src libstd-rust-web-dev lld-22 qemu-system-arm)
# The thumb targets link with `rust-lld`. Debian's rustc-web 1.96.0+dfsg1-1~deb12u2 no longer
# ships it: it moved to rust-web-llvm (a Recommends, which --no-install-recommends skips).
# Installed below where the archive has it; older rustc-web builds had rust-lld themselves.
need_lld=false
command -v rust-lld >/dev/null 2>&1 || need_lld=true
# GNU size (binutils) reads the section sizes; it comes with any C toolchain, but make sure.
command -v size >/dev/null 2>&1 || packages+=(binutils)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ] || $need_lld; then
  step "installing ${missing[*]} (apt)$($need_lld && echo ", and rust-lld if packaged")"
  sudo=()
  [ "$(id -u)" -eq 0 ] || sudo=(sudo -n)
  "${sudo[@]}" apt-get update -q </dev/null
  if [ "${#missing[@]}" -gt 0 ]; then
    "${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}" </dev/null
  fi
  if $need_lld && ! command -v rust-lld >/dev/null 2>&1 \
    && apt-cache show rust-web-llvm >/dev/null 2>&1; then
    "${sudo[@]}" apt-get install -y -q --no-install-recommends rust-web-llvm </dev/null
  fi
fi
rustc_bin=$(dpkg -L rustc-web | grep -m1 '^/usr/bin/rustc$' || dpkg -L rustc-web | grep -m1 'bin/rustc$')
cargo_bin=$(dpkg -L cargo-web | grep -m1 '^/usr/bin/cargo$' || dpkg -L cargo-web | grep -m1 'bin/cargo$')
# rustup's proxies come first on PATH: name Debian's compiler explicitly. RUSTC_BOOTSTRAP lets
# the stable 1.96 compiler take `-Z build-std` and mcu/.cargo/config.toml's [unstable] table.
export RUSTC="$rustc_bin" RUSTC_BOOTSTRAP=1 CARGO_TERM_COLOR=never
unset RUSTFLAGS RUSTC_WRAPPER CARGO_BUILD_TARGET || true
"$RUSTC" --version
"$cargo_bin" --version
qemu-system-arm --version | head -n1

# ---- Variants: target-cpu, QEMU board, controller scalar, target dir. --------------------
all_variants="m4-f32 m7-f64 m7-f32"
variants=${MCU_VARIANTS:-$all_variants}
base=${MCU_TARGET_BASE:-$root/target/mcu}
timeout_s=${MCU_TIMEOUT_S:-1800}
logdir="$base-logs"
mkdir -p "$logdir"

variant() {
  case "$1" in
    m4-f32) cpu=cortex-m4 board=mps2-an386 scalar=f32 tdir="$base-m4" ;;
    m7-f64) cpu=cortex-m7 board=mps2-an500 scalar=f64 tdir="$base-m7" ;;
    m7-f32) cpu=cortex-m7 board=mps2-an500 scalar=f32 tdir="$base-m7" ;;
    *) echo "unknown variant $1 (known: $all_variants)" >&2; exit 2 ;;
  esac
  name="ahpf-mcu [$cpu $scalar]"
  elf="$tdir/ahpf-mcu-$1.elf"
  log="$logdir/$1.log"
}

# Builds one after the other (each already uses both cores).
for v in $variants; do
  variant "$v"
  step "$name: build (target dir $tdir)"
  (
    cd mcu
    CARGO_TARGET_DIR="$tdir" \
      CARGO_TARGET_THUMBV7EM_NONE_EABIHF_RUSTFLAGS="-C target-cpu=$cpu" \
      AHPF_MCU_NAME="$name" AHPF_MCU_VARIANT="$v" \
      "$cargo_bin" build --release --locked --features "$scalar"
  )
  cp "$tdir/thumbv7em-none-eabihf/release/ahpf-mcu" "$elf"
done

# QEMU is single-threaded: run the variants side by side, each into its own log.
step "running $variants on QEMU (-icount shift=0), side by side"
pids=()
for v in $variants; do
  variant "$v"
  rm -f "$log" "$log.rc"
  (
    set +e
    timeout "$timeout_s" qemu-system-arm -machine "$board" -cpu "$cpu" -nographic -monitor none \
      -semihosting-config enable=on,target=native -icount shift=0 -kernel "$elf" </dev/null >"$log" 2>&1
    echo $? >"$log.rc"
  ) &
  pids+=($!)
done
for p in "${pids[@]}"; do wait "$p" || true; done

rows=()
failed=0
for v in $variants; do
  variant "$v"
  step "$name on $board"
  cat "$log"
  rc=$(cat "$log.rc" 2>/dev/null || echo 255)
  if [ "$rc" -ne 0 ]; then
    echo "$name: QEMU exit status $rc (FAILED)" >&2
    failed=1
  fi
  # Section sizes (GNU size reads any ELF). Flash holds the vector table, code, constants and
  # the initial image of .data; RAM holds .data, .bss and .uninit (the stack is the rest).
  sec() { size -A "$elf" | awk -v s="$1" '$1 == s { print $2; f = 1 } END { if (!f) print 0 }'; }
  text=$(sec .text) rodata=$(sec .rodata) vt=$(sec .vector_table) data=$(sec .data)
  bss=$(sec .bss) uninit=$(sec .uninit)
  flash=$((vt + text + rodata + data))
  ram=$((data + bss + uninit))
  # One row per law and phase (RESULT lines of the firmware).
  for lp in "paper s2" "default tare" "default s2"; do
    set -- $lp
    result=$(grep -m1 " RESULT law=$1 phase=$2 " "$log" || true)
    field() { sed -n "s/.* $1=\([0-9A-Za-z,-]*\).*/\1/p" <<<"$result"; }
    mean=$(field instr_mean) median=$(field instr_median) p99=$(field instr_p99) max=$(field instr_max)
    max_at=$(field instr_max_at) over=$(field over2x) stk=$(field stack) stk_total=$(field stack_total)
    budget=$(field budget)
    [ "$1" = paper ] && budget="-"
    rows+=("| $cpu ($board) | $scalar | $1 | $2 | ${mean:-?} | ${median:-?} | ${p99:-?} | ${max:-?} (${max_at:-?}) | ${over:-?} | $text | $rodata | $flash | $ram | ${stk:-?} | ${stk_total:-?} | ${budget:-?} | $rc |")
  done
  grep ' budget ' "$log" || true
done

step "results (instructions per AHPF control cycle over each phase's 10 000 cycles: mean = total/10 000; median and p99 to 256; max with its cycle; steps over twice the median)"
echo "| CPU (QEMU board) | controller scalar | law | phase | instr/cycle mean | median | p99 | max (cycle) | > 2x median | .text B | .rodata B | flash B | RAM (.data+.bss) B | stack of one step B | stack of the program B | budget | exit |"
echo "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|"
printf '%s\n' "${rows[@]}"
echo "(flash = .vector_table + .text + .rodata + .data: the whole image, i.e. controller, plant, testbed loop and formatting)"
if [ "$failed" -ne 0 ]; then
  echo "mcu: FAILED" >&2
  exit 1
fi
echo "mcu: OK"
