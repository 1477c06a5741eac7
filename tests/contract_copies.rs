//! The repository carries its own copies of the contract (`docs/spec.md`) and its float64
//! vectors (`tests/golden/cases.json`), so a clone stands alone. Where the steering folder
//! `../shared/` sits beside the clone (the developers' and CI's machines), the copies must
//! equal it byte for byte (the spec's one pointer to the vectors names their place in the
//! clone); without it there is nothing to compare and nothing is needed.

use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The one line the repository's copy words differently: where the vectors live in a clone.
const SPEC_VECTORS: (&str, &str) = (
    "Test vectors: `../shared/golden/cases.json` holds",
    "Test vectors: `tests/golden/cases.json` holds",
);

/// `(copy in the repository, original under ../shared)`.
const COPIES: [(&str, &str); 2] = [
    ("docs/spec.md", "SPEC.md"),
    ("tests/golden/cases.json", "golden/cases.json"),
];

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn the_repositorys_contract_equals_the_shared_one_when_it_is_there() {
    let shared = repo().join("../shared");
    for (copy, original) in COPIES {
        let ours = read(&repo().join(copy));
        assert!(!ours.is_empty(), "{copy} is empty");
        if !shared.is_dir() {
            eprintln!("no ../shared beside the clone: {copy} is the contract");
            continue;
        }
        let mut theirs = read(&shared.join(original));
        if copy == "docs/spec.md" {
            let text = String::from_utf8_lossy(&theirs).replace(SPEC_VECTORS.0, SPEC_VECTORS.1);
            theirs = text.into_bytes();
        }
        assert!(
            ours == theirs,
            "{copy} differs from ../shared/{original}: copy it again (cp ../shared/{original} {copy})"
        );
    }
}
