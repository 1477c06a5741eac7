//! Replays every input the fuzzers kept — corpora (`fuzz/corpus/<target>/`) and crash inputs
//! (`fuzz/artifacts/<target>/`, fixed since) — through the same entry points cargo fuzz
//! runs (`kpe_node::fuzzing`), so a regression fails CI on stable Rust.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::PathBuf;

use kpe_node::fuzzing;

/// The largest single allocation any input may cause. The fuzzers run with libFuzzer's
/// malloc limit (the RSS limit, 2 GiB); here, on a machine that commits memory lazily, a huge
/// `reserve` would pass unnoticed, so every request is watched instead.
const MAX_ALLOCATION: usize = 512 << 20;

thread_local! {
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

/// The system allocator, noting the largest request made on each thread.
struct Watching;

// SAFETY: every call is passed to the system allocator unchanged.
unsafe impl GlobalAlloc for Watching {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = LARGEST.try_with(|l| l.set(l.get().max(layout.size())));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = LARGEST.try_with(|l| l.set(l.get().max(new_size)));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Watching = Watching;

fn inputs(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut out = Vec::new();
    for dir in ["corpus", "artifacts"] {
        let Ok(entries) = std::fs::read_dir(root.join(dir).join(target)) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_file() {
                let bytes = std::fs::read(&p).expect("read corpus file");
                out.push((p, bytes));
            }
        }
    }
    out.sort();
    out
}

fn replay(target: &str, f: fn(&[u8])) {
    let all = inputs(target);
    assert!(!all.is_empty(), "no corpus for {target}");
    let mut slowest = (std::time::Duration::ZERO, PathBuf::new());
    for (path, bytes) in &all {
        LARGEST.with(|l| l.set(0));
        let start = std::time::Instant::now();
        // A panic here names the input that caused it.
        let r = std::panic::catch_unwind(|| f(bytes));
        assert!(r.is_ok(), "{target} panics on {}", path.display());
        if start.elapsed() > slowest.0 {
            slowest = (start.elapsed(), path.clone());
        }
        let largest = LARGEST.with(Cell::get);
        assert!(
            largest <= MAX_ALLOCATION,
            "{target} allocates {largest} bytes at once on {}",
            path.display()
        );
    }
    eprintln!(
        "{target}: {} inputs, slowest {:?} ({})",
        all.len(),
        slowest.0,
        slowest.1.display()
    );
    // Measured under 0.21 s in release on a quiet machine; the bound leaves room for a busy
    // one, and still fails the pathological inputs the fuzzers found (53 s, 145 s).
    assert!(
        slowest.0 < SLOWEST_INPUT,
        "{target}: {} takes {:?}",
        slowest.1.display(),
        slowest.0
    );
}

/// No kept input may take this long (release build).
const SLOWEST_INPUT: std::time::Duration = std::time::Duration::from_secs(2);

#[test]
fn cdr_inputs_corpus() {
    replay("cdr_inputs", fuzzing::cdr_inputs);
}

#[test]
fn compressed_image_corpus() {
    replay("compressed_image", fuzzing::compressed_image);
}

#[test]
fn mcap_input_corpus() {
    replay("mcap_input", fuzzing::mcap_input);
}

#[test]
fn params_file_corpus() {
    replay("params_file", fuzzing::params_file);
}

#[test]
fn ros_args_corpus() {
    replay("ros_args", fuzzing::ros_args);
}

#[test]
fn calibration_corpus() {
    replay("calibration", fuzzing::calibration);
}
