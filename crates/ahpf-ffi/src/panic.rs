//! The panic handler of the C library: a trap, never an unwind.
//!
//! Nothing in this crate or in `ahpf-core` panics on any input (every failure is a status);
//! the handler exists because a `no_std` staticlib must have one. The profiles set
//! `panic = "abort"`, so no unwinding code is emitted, and the handler executes the target's
//! undefined-instruction trap: `SIGILL` on a hosted system, a HardFault on a Cortex-M.
//! The crate's own tests link `std` and its handler instead (feature `std`).

#[cfg(not(any(test, feature = "std")))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    trap()
}

/// Executes the target's permanently undefined instruction; never returns.
#[cfg(not(any(test, feature = "std")))]
#[inline(always)]
fn trap() -> ! {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    // SAFETY: `ud2` only raises the invalid-opcode exception; it touches no memory.
    unsafe {
        core::arch::asm!("ud2", options(noreturn, nomem, nostack))
    }
    #[cfg(any(target_arch = "arm", target_arch = "aarch64"))]
    // SAFETY: `udf #0` only raises the undefined-instruction exception; it touches no memory.
    unsafe {
        core::arch::asm!("udf #0", options(noreturn, nomem, nostack))
    }
    #[cfg(not(any(
        target_arch = "x86",
        target_arch = "x86_64",
        target_arch = "arm",
        target_arch = "aarch64"
    )))]
    loop {
        core::hint::spin_loop();
    }
}

/// The personality routine of unwinding, which the precompiled `core` of hosted targets
/// (built with unwinding) refers to from its unwind tables even with `panic = "abort"`.
/// Nothing calls it: this library never unwinds. (Bare-metal builds compile `core` with
/// `panic = "abort"` and need none.)
#[cfg(not(any(test, feature = "std", target_os = "none")))]
#[unsafe(no_mangle)]
pub extern "C" fn rust_eh_personality() {}
