//! The allocator settings of the `quadplan` binary ([`quadplan::memory`]) keep a freed block
//! of the size of a QP subproblem in the heap, where the next one reuses it.

#[cfg(all(target_os = "linux", target_env = "gnu"))]
#[test]
fn a_freed_block_stays_in_the_heap_for_reuse() {
    const BLOCK_BYTES: usize = 8 << 20;
    quadplan::memory::retain_freed_memory();
    // SAFETY: mallinfo2 only reads malloc's statistics (all arenas).
    let free_before = unsafe { libc::mallinfo2() }.fordblks;
    let block = std::hint::black_box(vec![1_u8; BLOCK_BYTES]);
    // SAFETY: as above.
    let mapped_while_held = unsafe { libc::mallinfo2() }.hblkhd;
    drop(block);
    // SAFETY: as above.
    let free_after = unsafe { libc::mallinfo2() }.fordblks;
    // With glibc's defaults the block is a mapping of its own (counted in `hblkhd`), returned
    // to the kernel when freed, so the free bytes in the heap do not grow. (The block may take
    // in free bytes that were there before, so the test is on the sum, not the increase.)
    assert!(
        mapped_while_held < BLOCK_BYTES,
        "the block was mapped on its own ({mapped_while_held} bytes in mappings)"
    );
    assert!(
        free_after >= BLOCK_BYTES,
        "the freed block left the heap: {free_before} → {free_after} free bytes"
    );
}
