//! SROS2 as rcl reads it: `ROS_SECURITY_ENABLE`, `ROS_SECURITY_KEYSTORE`,
//! `ROS_SECURITY_ENCLAVE_OVERRIDE` and `ROS_SECURITY_STRATEGY` decide whether the DDS
//! participant runs DDS Security and from which enclave folder (SPEC §5, "Security").
//! ros2-client and RustDDS take an enclave folder but read none of these variables, so every
//! front end that joins the graph (`run`, `record`, `replay --publish ros2`) resolves them here.
//!
//! The resolution is pure (the environment comes in as a lookup function) so that its rules
//! are unit-tested without touching the process environment.

use std::{
    fmt,
    path::{Path, PathBuf},
};

use thiserror::Error;

/// The files `ros2 security create_enclave` writes into an enclave folder, which RustDDS reads
/// under these names (rmw_dds_common's defaults).
pub const ENCLAVE_FILES: [&str; 6] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

#[derive(Debug, Error, PartialEq)]
pub enum SecurityError {
    #[error(
        "ROS_SECURITY_STRATEGY=Enforce but ROS_SECURITY_KEYSTORE is not set (security cannot be enforced)"
    )]
    NoKeystore,
    #[error("ROS_SECURITY_STRATEGY=Enforce: enclave folder {} not found", .0.display())]
    NoEnclave(PathBuf),
    #[error("ROS_SECURITY_STRATEGY=Enforce: cannot read {}: {reason}", .path.display())]
    Unreadable { path: PathBuf, reason: String },
    #[error("enclave name {0:?} is not an absolute ROS name (like /robot/kpe_encoder)")]
    BadEnclaveName(String),
}

/// What the participant runs with.
#[derive(Debug, Clone, PartialEq)]
pub enum Security {
    /// `ROS_SECURITY_ENABLE` is not `true`.
    Off,
    /// Enabled, but Permissive found no usable enclave: unsecured, with the reason said once.
    Unsecured { reason: String },
    /// DDS Security from `dir` (the enclave `name`), as the governance file asks.
    On {
        name: String,
        dir: PathBuf,
        enforce: bool,
    },
}

impl fmt::Display for Security {
    /// The diagnostics' `security` value.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Security::Off => write!(f, "off"),
            Security::Unsecured { .. } => write!(f, "off (permissive: no usable enclave)"),
            Security::On { name, enforce, .. } => {
                let how = if *enforce { "enforce" } else { "permissive" };
                write!(f, "on ({how}, enclave {name})")
            }
        }
    }
}

/// Resolves the security settings from `env` (a variable lookup), for a node `node_name` in
/// namespace `ns` and the `--enclave` ros-arg, if given. `ROS_SECURITY_ENCLAVE_OVERRIDE`
/// wins over `--enclave`, which wins over the default `/<namespace>/<node name>`.
pub fn resolve(
    env: impl Fn(&str) -> Option<String>,
    ns: &str,
    node_name: &str,
    enclave_arg: Option<&str>,
) -> Result<Security, SecurityError> {
    // rcl compares these two exactly: "true" and "Enforce", anything else is off / Permissive.
    if env("ROS_SECURITY_ENABLE").as_deref() != Some("true") {
        return Ok(Security::Off);
    }
    let enforce = env("ROS_SECURITY_STRATEGY").as_deref() == Some("Enforce");
    let name = env("ROS_SECURITY_ENCLAVE_OVERRIDE")
        .filter(|s| !s.is_empty())
        .or_else(|| enclave_arg.map(str::to_string))
        .unwrap_or_else(|| default_enclave(ns, node_name));
    let found = enclave_dir(env("ROS_SECURITY_KEYSTORE"), &name).and_then(|dir| {
        ENCLAVE_FILES
            .iter()
            .try_for_each(|f| readable(&dir.join(f)))
            .map(|()| dir)
    });
    match found {
        Ok(dir) => Ok(Security::On { name, dir, enforce }),
        Err(e) if enforce => Err(e),
        Err(e) => Ok(Security::Unsecured {
            reason: e.to_string().replace("ROS_SECURITY_STRATEGY=Enforce: ", ""),
        }),
    }
}

/// `/<namespace>/<node name>`, the enclave a node gets without an override.
fn default_enclave(ns: &str, node_name: &str) -> String {
    let ns = ns.trim_end_matches('/');
    let ns = ns.strip_prefix('/').unwrap_or(ns);
    if ns.is_empty() {
        format!("/{node_name}")
    } else {
        format!("/{ns}/{node_name}")
    }
}

/// `<keystore>/enclaves/<enclave without its leading slash>`, which must be a folder.
fn enclave_dir(keystore: Option<String>, name: &str) -> Result<PathBuf, SecurityError> {
    let keystore = keystore
        .filter(|k| !k.is_empty())
        .ok_or(SecurityError::NoKeystore)?;
    let rel = name
        .strip_prefix('/')
        .filter(|r| r.split('/').all(|p| !p.is_empty() && p != ".." && p != "."))
        .ok_or_else(|| SecurityError::BadEnclaveName(name.to_string()))?;
    let dir = Path::new(&keystore).join("enclaves").join(rel);
    if dir.is_dir() {
        Ok(dir)
    } else {
        Err(SecurityError::NoEnclave(dir))
    }
}

fn readable(path: &Path) -> Result<(), SecurityError> {
    match std::fs::read(path) {
        Ok(bytes) if !bytes.is_empty() => Ok(()),
        Ok(_) => Err(SecurityError::Unreadable {
            path: path.to_path_buf(),
            reason: "empty file".into(),
        }),
        Err(e) => Err(SecurityError::Unreadable {
            path: path.to_path_buf(),
            reason: e.to_string(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;

    use super::*;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> + use<> {
        let m: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| m.get(k).cloned()
    }

    /// A keystore holding enclave `rel` with all six files (`missing` left out).
    fn keystore(rel: &str, missing: Option<&str>) -> tempfile::TempDir {
        let root = tempfile::tempdir().expect("temp dir");
        let dir = root.path().join("enclaves").join(rel);
        std::fs::create_dir_all(&dir).expect("enclave dir");
        for f in ENCLAVE_FILES.iter().filter(|f| Some(**f) != missing) {
            std::fs::write(dir.join(f), b"x").expect("file");
        }
        root
    }

    #[test]
    fn off_unless_enable_is_exactly_true() {
        for v in ["TRUE", "1", "yes", ""] {
            let e = env(&[
                ("ROS_SECURITY_ENABLE", v),
                ("ROS_SECURITY_STRATEGY", "Enforce"),
            ]);
            assert_eq!(resolve(e, "/", "n", None), Ok(Security::Off), "{v}");
        }
    }

    #[test]
    fn default_enclave_is_namespace_and_node_name() {
        let ks = keystore("robot/arm/kpe_encoder", None);
        let k = ks.path().to_string_lossy().to_string();
        let e = env(&[
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_STRATEGY", "Enforce"),
            ("ROS_SECURITY_KEYSTORE", &k),
        ]);
        let got = resolve(&e, "/robot/arm/", "kpe_encoder", None).expect("found");
        assert_eq!(
            got,
            Security::On {
                name: "/robot/arm/kpe_encoder".into(),
                dir: ks.path().join("enclaves/robot/arm/kpe_encoder"),
                enforce: true
            }
        );
        assert_eq!(
            got.to_string(),
            "on (enforce, enclave /robot/arm/kpe_encoder)"
        );
        // In the root namespace, the enclave is /<node name>.
        let ks = keystore("kpe_encoder", None);
        let k = ks.path().to_string_lossy().to_string();
        let e = env(&[
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_KEYSTORE", &k),
        ]);
        assert!(matches!(
            resolve(e, "/", "kpe_encoder", None),
            Ok(Security::On { enforce: false, .. })
        ));
    }

    #[test]
    fn override_wins_over_enclave_argument() {
        let ks = keystore("shared", None);
        let k = ks.path().to_string_lossy().to_string();
        let base = [
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_KEYSTORE", &k),
        ];
        let with_override = [
            base.as_slice(),
            &[("ROS_SECURITY_ENCLAVE_OVERRIDE", "/shared")],
        ]
        .concat();
        let got = resolve(env(&with_override), "/", "n", Some("/elsewhere"));
        assert!(matches!(got, Ok(Security::On { ref name, .. }) if name == "/shared"));
        let got = resolve(env(&base), "/", "n", Some("/shared"));
        assert!(matches!(got, Ok(Security::On { ref name, .. }) if name == "/shared"));
    }

    #[test]
    fn enforce_names_what_is_missing() {
        let e = env(&[
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_STRATEGY", "Enforce"),
        ]);
        assert_eq!(resolve(e, "/", "n", None), Err(SecurityError::NoKeystore));

        let ks = keystore("n", Some("permissions.p7s"));
        let k = ks.path().to_string_lossy().to_string();
        let e = env(&[
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_STRATEGY", "Enforce"),
            ("ROS_SECURITY_KEYSTORE", &k),
        ]);
        let err = resolve(&e, "/", "n", None).expect_err("missing file");
        let line = err.to_string();
        assert!(line.contains("enclaves/n/permissions.p7s"), "{line}");
        assert!(!line.contains('\n'));
        let err = resolve(&e, "/", "other", None).expect_err("missing enclave");
        assert_eq!(
            err,
            SecurityError::NoEnclave(ks.path().join("enclaves/other"))
        );
        let err = resolve(&e, "/", "n", Some("/../n")).expect_err("escapes the keystore");
        assert_eq!(err, SecurityError::BadEnclaveName("/../n".into()));
    }

    #[test]
    fn permissive_runs_unsecured_and_says_why() {
        let e = env(&[
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_STRATEGY", "Permissive"),
        ]);
        match resolve(e, "/", "n", None) {
            Ok(Security::Unsecured { reason }) => assert!(reason.contains("KEYSTORE"), "{reason}"),
            other => panic!("{other:?}"),
        }
    }
}
