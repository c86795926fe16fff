//! Process-wide allocator settings for planning.
//!
//! The SQP builds its QP subproblems as dense blocks of about a megabyte (rows × variables) and
//! frees them a few milliseconds later, thousands of times a solve. With glibc's defaults the
//! freed top of the heap goes back to the kernel and the next block is faulted in again, page by
//! page: one solve of `example1-fine` (then on 80 samples, from the command line) took 50
//! thousand page faults, and each of eleven in one process (the benchmark's, or an editing
//! session's) 17 thousand. With
//! these settings the single solve takes about 2 thousand, and the eleven 2.7 thousand in all.
//! Keeping freed memory in the process turns those faults into plain reuse, for about a
//! megabyte more of resident memory.
//!
//! The library never calls this itself: an allocator policy belongs to the program. The
//! `quadplan` binary (command line and editor) and the solve benchmarks call it once at start.

/// Keeps freed heap memory for reuse instead of returning it to the kernel (glibc on Linux;
/// elsewhere it does nothing). Call it once, early; it is safe to call again.
pub fn retain_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // Blocks under 32 MiB come from the heap rather than fresh mappings, and the heap's
        // top is trimmed only beyond 64 MiB. Setting the thresholds explicitly also turns off
        // glibc's own adjustment of them.
        const MMAP_THRESHOLD_BYTES: libc::c_int = 32 << 20;
        const TRIM_THRESHOLD_BYTES: libc::c_int = 64 << 20;
        // SAFETY: mallopt only changes malloc's tuning parameters; it takes plain integers and
        // is safe to call at any time, from any thread. A refusal (return value 0) leaves the
        // defaults, which are correct, only slower.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES);
            libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES);
        }
    }
}
