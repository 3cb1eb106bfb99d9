//! Allocator settings for a learner process that uses glibc's malloc. Call
//! [`tune_allocator`] first thing in `main`, before any other thread exists
//! (the learner's examples do; the `piper` binary has mimalloc as its global
//! allocator instead, which needs no tuning and was faster at every size
//! measured, `deploy/Cargo.toml`).

/// Keeps large freed blocks in glibc's heap instead of returning them to the
/// kernel: burn allocates a fresh buffer per tensor op, and at TQC's sizes
/// (e.g. the [512, 25, 46] quantile-loss tensors) every op otherwise pays an
/// mmap, page faults and an munmap — measured 30 % of a reduced-TQC update
/// (`piper bench updates --configs tqc_reduced` with and without).
pub fn tune_allocator() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets allocator parameters; called before any
    // other thread exists.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 512 << 20);
        libc::mallopt(libc::M_TOP_PAD, 64 << 20);
    }
}
