//! The Python package (`python/`, issue 31) is built from this checkout into a venv of its own
//! (`python/tests/requirements.txt`) and its pytest suite runs here, so `cargo test --release` covers it: the API and its
//! errors, fork and spawn workers, every value and byte against `kpe_node replay`, and (with
//! the `replay` feature) whole logs written as the command writes them.

mod common;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// `pip install ./python`, with `maturin_args` (as MATURIN_PEP517_ARGS) when given. pip builds
/// the wheel with maturin from PyPI; cargo's own target folder (python/target) keeps the
/// rebuild incremental.
fn install(python: &Path, root: &Path, maturin_args: &str) {
    let out = Command::new(python)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
        ])
        .arg(root.join("python"))
        .env("MATURIN_PEP517_ARGS", maturin_args)
        .output()
        .expect("run pip");
    assert!(
        out.status.success(),
        "pip install ./python failed:\n{}",
        text(&out)
    );
}

#[test]
fn the_python_package_builds_and_its_pytest_suite_passes() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let python = common::python_package_venv();
    // As the README installs it: no MCAP in the wheel, and it encodes.
    install(&python, &root, "");
    let smoke = Command::new(&python)
        .args([
            "-c",
            "import kpe_node, numpy as np; assert not hasattr(kpe_node, 'replay'); \
             cam = kpe_node.Camera([500,0,320, 0,500,240, 0,0,1], [], '', 640, 480); \
             print(kpe_node.Encoder().encode(cam, np.array([[1., 2., 30., 40.]]))['sparse'].shape)",
        ])
        .current_dir(&root)
        .output()
        .expect("run python");
    assert!(smoke.status.success(), "{}", text(&smoke));
    assert_eq!(String::from_utf8_lossy(&smoke.stdout).trim(), "(1, 80)");
    // With `replay`, so that no test of the suite is skipped.
    install(&python, &root, "--features replay");
    let out = Command::new(&python)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(root.join("python/tests"))
        .env("KPE_BIN", env!("CARGO_BIN_EXE_kpe_node"))
        // Not from python/: its source folder would shadow the installed package.
        .current_dir(&root)
        .output()
        .expect("run pytest");
    let all = text(&out);
    let summary = all
        .lines()
        .rev()
        .find(|l| l.contains(" passed"))
        .unwrap_or("");
    // Past the harness's capture: pytest's closing line, where a user sees the counts.
    let _ = writeln!(
        std::io::stderr(),
        "python package (pytest): {}",
        summary.trim()
    );
    assert!(out.status.success(), "pytest failed:\n{all}");
    assert!(!summary.contains("skipped"), "{summary}");
}
