//! The Python package (`python/`, issue 31) is built from this checkout into the peers' venv
//! and its pytest suite runs here, so `cargo test --release` covers it: the API and its
//! errors, fork and spawn workers, and every value and byte against `kpe_node replay`.

mod common;

use std::io::Write;
use std::path::PathBuf;
use std::process::Command;

#[test]
fn the_python_package_builds_and_its_pytest_suite_passes() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let python = common::python();
    // pip builds the wheel with maturin (from PyPI, as pyproject.toml asks); cargo's own
    // target folder (python/target) keeps the rebuild incremental.
    let install = Command::new(&python)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
        ])
        .arg(root.join("python"))
        .output()
        .expect("run pip");
    assert!(
        install.status.success(),
        "pip install ./python failed:\n{}{}",
        String::from_utf8_lossy(&install.stdout),
        String::from_utf8_lossy(&install.stderr)
    );
    let out = Command::new(&python)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(root.join("python/tests"))
        .env("KPE_BIN", env!("CARGO_BIN_EXE_kpe_node"))
        // Not from python/: its source folder would shadow the installed package.
        .current_dir(&root)
        .output()
        .expect("run pytest");
    let text = String::from_utf8_lossy(&out.stdout);
    // Past the harness's capture: pytest's closing line, where a user sees the counts.
    if let Some(line) = text.lines().rev().find(|l| l.contains(" passed")) {
        let _ = writeln!(
            std::io::stderr(),
            "python package (pytest): {}",
            line.trim()
        );
    }
    assert!(
        out.status.success(),
        "pytest failed:\n{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
