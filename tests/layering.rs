//! The shape of `src/` (issue 30): no import cycle between files and no function over 80
//! lines, checked by `tests/scripts/layering.py`, which names each breach.

use std::path::PathBuf;
use std::process::Command;

#[test]
fn src_has_no_import_cycles_and_no_function_over_80_lines() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new("python3")
        .arg(root.join("tests/scripts/layering.py"))
        .arg(root.join("src"))
        .arg("80")
        .output()
        .expect("python3 runs the layering check");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("0 import cycles, 0 functions over 80 lines"),
        "{text}"
    );
}
