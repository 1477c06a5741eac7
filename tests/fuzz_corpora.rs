//! Replays every input the fuzzers kept — corpora (`fuzz/corpus/<target>/`) and crash inputs
//! (`fuzz/artifacts/<target>/`, fixed since) — through the same entry points cargo fuzz
//! runs (`kpe_node::fuzzing`), so a regression fails CI on stable Rust.

use std::path::PathBuf;

use kpe_node::fuzzing;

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
    for (path, bytes) in &all {
        // A panic here names the input that caused it.
        let r = std::panic::catch_unwind(|| f(bytes));
        assert!(r.is_ok(), "{target} panics on {}", path.display());
    }
}

#[test]
fn cdr_inputs_corpus() {
    replay("cdr_inputs", fuzzing::cdr_inputs);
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
