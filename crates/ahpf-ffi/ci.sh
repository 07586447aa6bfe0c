#!/usr/bin/env bash
# Checks the C ABI: format, clippy, the crate's tests (the header regenerated and compared,
# the error paths, the ABI against the Rust API bit for bit, random inputs), then the C
# programs as C11 and as C++17 against the built staticlib: the S2 loop bit for bit against
# the Rust loop, the C-side error paths, the minimal loop of docs/c-abi.md; then (unless
# AHPF_FFI_MCU=0) the same S2 loop cross-compiled for Cortex-M4F / Cortex-M7 and run under
# QEMU, with its instructions per ahpf_step call next to the Rust MCU build's.
#
#   crates/ahpf-ffi/ci.sh                  # everything
#   AHPF_FFI_MCU=0 crates/ahpf-ffi/ci.sh   # host only
#   AHPF_FFI_MCU_VARIANTS="m7-f64" crates/ahpf-ffi/ci.sh
#   AHPF_FFI_HOST=0 crates/ahpf-ffi/ci.sh   # the MCU part only
#
# AHPF_FFI_MCU_TARGET_BASE (default target/mcu in this crate): the cargo target dirs of the
# thumb builds are $AHPF_FFI_MCU_TARGET_BASE-m4 and -m7.
#
# Host part: Rust and gcc/g++. MCU part: installs (apt, as root or through `sudo -n`)
# gcc-arm-none-eabi, libnewlib-arm-none-eabi, qemu-system-arm and Debian's rustc-web,
# cargo-web, rust-web-src, libstd-rust-web-dev if missing (as scripts/mcu.sh, whose
# toolchain notes apply: rustup has no thumb target here, `-Z build-std` needs
# RUSTC_BOOTSTRAP=1 with Debian's rustc 1.96).
set -euo pipefail
cd "$(dirname "$0")"
crate=$PWD
export CARGO_TERM_COLOR=never
out=target/c
mkdir -p "$out"

step() { printf '\n--> %s\n' "$*"; }

warn=(-Wall -Wextra -Werror -pedantic)
if [ "${AHPF_FFI_HOST:-1}" != 0 ]; then
step "ahpf-ffi: format, clippy, docs (warnings are errors)"
cargo fmt --check
cargo clippy --locked --all-targets -- -D warnings
cargo clippy --locked --all-targets --features testbed -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc --locked --no-deps

step "ahpf-ffi: tests (header up to date, error paths, ABI = Rust API bit for bit, random inputs)"
cargo test --locked

# gcc comes with any Rust setup (the linker); g++ may not: installed like the MCU packages.
if ! command -v g++ >/dev/null 2>&1; then
  step "installing g++ (apt)"
  sudo=()
  [ "$(id -u)" -eq 0 ] || sudo=(sudo -n)
  "${sudo[@]}" apt-get update -q </dev/null
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -q --no-install-recommends g++ </dev/null
fi

step "ahpf-ffi: the staticlib, and the header alone as C11 and C++17 (-pedantic)"
# The staticlib alone (`cargo rustc --crate-type staticlib`): compiled together with the rlib
# and cdylib crate types, LTO keeps every Rust symbol and the step costs more (+820
# instructions per call on the Cortex-M7, f64).
cargo rustc --release --locked --crate-type staticlib
cp target/release/libahpf_ffi.a "$out/libahpf_ffi.a"
cargo rustc --release --locked --crate-type staticlib --features testbed
cp target/release/libahpf_ffi.a "$out/libahpf_ffi_testbed.a"
printf '#include "ahpf.h"\nint main(void) { return AHPF_CODE_OK; }\n' >"$out/header_only.c"
gcc -std=c11 "${warn[@]}" -Iinclude -c "$out/header_only.c" -o "$out/header_only_c.o"
g++ -std=c++17 "${warn[@]}" -Iinclude -x c++ -c "$out/header_only.c" -o "$out/header_only_cxx.o"

# Builds c/<sources> as C11 and as C++17 against a staticlib, then runs both.
c_and_cxx() {
  local name=$1 lib=$2
  shift 2
  local srcs=()
  for s in "$@"; do srcs+=("c/$s"); done
  gcc -std=c11 "${warn[@]}" -O2 -Iinclude -Ic "${srcs[@]}" "$lib" -lm -o "$out/$name-c"
  g++ -std=c++17 "${warn[@]}" -O2 -Iinclude -Ic -x c++ "${srcs[@]}" -x none "$lib" -lm \
    -o "$out/$name-cxx"
  "$out/$name-c"
  "$out/$name-cxx"
}

step "C and C++: the S2 loop through the ABI, every torque against the Rust loop's bits"
c_and_cxx s2_loop "$out/libahpf_ffi_testbed.a" s2_loop.c platform_host.c
step "C and C++: bad input through the ABI (named status, nothing written)"
c_and_cxx error_paths "$out/libahpf_ffi_testbed.a" error_paths.c
step "C and C++: the minimal loop of docs/c-abi.md"
c_and_cxx minimal_loop "$out/libahpf_ffi_testbed.a" minimal_loop.c minimal_io_testbed.c
# The production library (no testbed) links on its own.
printf '#include "ahpf.h"\nint read_sensors(AhpfMeasurement *m, AhpfReference *r) { (void)m; (void)r; return 0; }\nvoid apply_torques(const double tau[6]) { (void)tau; }\n' >"$out/no_io.c"
gcc -std=c11 "${warn[@]}" -O2 -Iinclude c/minimal_loop.c "$out/no_io.c" "$out/libahpf_ffi.a" \
  -lm -o "$out/minimal_loop_plain"
"$out/minimal_loop_plain"
# Panic paths: the library's panic handler traps (never unwinds); count the call sites that
# reach it in a linked program.
panics=$(objdump -d --no-show-raw-insn "$out/s2_loop-c" | grep -cE '(call|jmp) .*panicking' || true)
echo "call sites of core::panicking in the linked x86_64 S2 program: $panics"
fi

if [ "${AHPF_FFI_MCU:-1}" = 0 ]; then
  echo "ahpf-ffi: OK (host; the MCU part skipped: AHPF_FFI_MCU=0)"
  exit 0
fi

# ---- Cortex-M under QEMU. ---------------------------------------------------------------
export DEBIAN_FRONTEND=noninteractive
packages=(gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm rustc-web cargo-web
  rust-web-src libstd-rust-web-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  step "installing ${missing[*]} (apt)"
  sudo=()
  [ "$(id -u)" -eq 0 ] || sudo=(sudo -n)
  "${sudo[@]}" apt-get update -q </dev/null
  "${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}" </dev/null
fi
rustc_bin=$(dpkg -L rustc-web | grep -m1 '^/usr/bin/rustc$' || dpkg -L rustc-web | grep -m1 'bin/rustc$')
cargo_bin=$(dpkg -L cargo-web | grep -m1 '^/usr/bin/cargo$' || dpkg -L cargo-web | grep -m1 'bin/cargo$')

variants=${AHPF_FFI_MCU_VARIANTS:-"m4-f32 m7-f64 m7-f32"}
variant() {
  case "$1" in
    m4-f32) cpu=cortex-m4 fpu=fpv4-sp-d16 board=mps2-an386 scalar=F32 ;;
    m7-f64) cpu=cortex-m7 fpu=fpv5-d16 board=mps2-an500 scalar=F64 ;;
    m7-f32) cpu=cortex-m7 fpu=fpv5-d16 board=mps2-an500 scalar=F32 ;;
    *) echo "unknown variant $1" >&2; exit 2 ;;
  esac
  tdir=${AHPF_FFI_MCU_TARGET_BASE:-$crate/target/mcu}-${cpu#cortex-}
  lib=$tdir/thumbv7em-none-eabihf/release/libahpf_ffi.a
  elf=$out/s2_loop-$1.elf
  log=$out/s2_loop-$1.log
}

built=""
for v in $variants; do
  variant "$v"
  case " $built " in *" $cpu "*) continue ;; esac
  step "staticlib for thumbv7em-none-eabihf, $cpu (Debian rustc, -Z build-std)"
  env -u RUSTFLAGS -u RUSTC_WRAPPER -u CARGO_BUILD_TARGET RUSTC="$rustc_bin" RUSTC_BOOTSTRAP=1 \
    CARGO_TARGET_DIR="$tdir" CARGO_TARGET_THUMBV7EM_NONE_EABIHF_RUSTFLAGS="-C target-cpu=$cpu" \
    "$cargo_bin" rustc --release --locked --crate-type staticlib --target thumbv7em-none-eabihf \
    --features testbed \
    -Z build-std=core,compiler_builtins -Z build-std-features=compiler-builtins-mem
  built="$built $cpu"
done

for v in $variants; do
  variant "$v"
  step "C loop for $cpu ($scalar): arm-none-eabi-gcc -std=c11, linked with the Rust staticlib"
  arm-none-eabi-gcc -std=c11 -Wall -Wextra -Werror -O2 -mcpu="$cpu" -mthumb -mfloat-abi=hard -mfpu="$fpu" \
    -ffunction-sections -fdata-sections -DS2_MCU_"$scalar" -Iinclude -Ic \
    c/s2_loop.c c/mcu/platform_mcu.c c/mcu/startup.c "$lib" \
    -nostartfiles -T c/mcu/mps2.ld -Wl,--gc-sections -Wl,-z,noexecstack --specs=nano.specs \
    -lc -lm -lgcc -o "$elf"
done

step "running $variants on QEMU (-icount shift=0), side by side"
pids=()
for v in $variants; do
  variant "$v"
  (
    set +e
    timeout "${MCU_TIMEOUT_S:-1800}" qemu-system-arm -machine "$board" -cpu "$cpu" -nographic \
      -monitor none -semihosting-config enable=on,target=native -icount shift=0 -kernel "$elf" \
      </dev/null >"$log" 2>&1
    echo $? >"$log.rc"
  ) &
  pids+=($!)
done
for p in "${pids[@]}"; do wait "$p" || true; done

failed=0
# The Rust MCU build's logs (scripts/mcu.sh), when it ran before this script.
rust_logs=${MCU_TARGET_BASE:-$crate/../../target/mcu}-logs
echo "| variant | C loop: ahpf_step instr mean | median | Rust loop (mcu/): Controller::step mean | median | torques |"
echo "|---|---:|---:|---:|---:|---|"
for v in $variants; do
  variant "$v"
  cat "$log" >&2
  rc=$(cat "$log.rc" 2>/dev/null || echo 255)
  [ "$rc" -eq 0 ] || failed=1
  field() { sed -n "s/.* $1=\([0-9]*\).*/\1/p" <<<"$2" | head -n1; }
  c=$(grep -m1 ' RESULT ' "$log" || true)
  r=$(grep -m1 ' RESULT ' "$rust_logs/$v.log" 2>/dev/null || true)
  same=$(grep -q 'bit for bit' "$log" && echo "bit for bit" || echo "DIFFER")
  echo "| $v | $(field instr_mean "$c") | $(field instr_median "$c") | $(field instr_mean "$r") | $(field instr_median "$r") | $same |"
done
if [ "$failed" -ne 0 ]; then
  echo "ahpf-ffi: MCU FAILED" >&2
  exit 1
fi
echo "ahpf-ffi: OK"
