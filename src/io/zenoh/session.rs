//! The session configuration rmw_zenoh_cpp uses, read from the same variables:
//! `ZENOH_SESSION_CONFIG_URI` (a JSON5 file replacing the default), `ZENOH_CONFIG_OVERRIDE`
//! (`key=value;...` laid over it) and `ZENOH_ROUTER_CHECK_ATTEMPTS` (how long to look for
//! the router before saying it is missing).
//!
//! The default is rmw_zenoh's for a node: a peer that connects to the router at
//! `tcp/localhost:7447`, listens on a loopback port of its own and does no multicast
//! scouting. One deliberate difference: a lost router is retried every second at most
//! (Zenoh's default backs off to 4 s), so the node is back within about a second of the
//! router's return.

use std::time::Duration;

use thiserror::Error;
use zenoh::{Config, Session, Wait};

#[derive(Debug, Error)]
pub enum SessionError {
    #[error("ZENOH_SESSION_CONFIG_URI={path:?}: {reason}")]
    ConfigFile { path: String, reason: String },
    #[error("ZENOH_CONFIG_OVERRIDE entry {entry:?}: {reason}")]
    Override { entry: String, reason: String },
    #[error("ZENOH_ROUTER_CHECK_ATTEMPTS={0:?} is not a whole number")]
    BadAttempts(String),
}

/// rmw_zenoh_cpp's default session configuration, as JSON5 keys and values.
const DEFAULTS: [(&str, &str); 5] = [
    ("mode", r#""peer""#),
    ("connect/endpoints", r#"["tcp/localhost:7447"]"#),
    ("listen/endpoints", r#"["tcp/localhost:0"]"#),
    ("scouting/multicast/enabled", "false"),
    (
        "connect/retry",
        "{ period_init_ms: 250, period_max_ms: 1000, period_increase_factor: 2 }",
    ),
];

/// The configuration a node's session opens with, from the environment (`var`).
pub fn open_session_config(var: impl Fn(&str) -> Option<String>) -> Result<Config, SessionError> {
    let mut config = match var("ZENOH_SESSION_CONFIG_URI").filter(|p| !p.trim().is_empty()) {
        Some(path) => {
            let path = path.trim().to_string();
            Config::from_file(&path).map_err(|e| SessionError::ConfigFile {
                reason: e.to_string(),
                path,
            })?
        }
        None => {
            let mut c = Config::default();
            for (key, value) in DEFAULTS {
                // Fixed keys of Zenoh 1.x's schema: a failure is a wrong pin of the crate.
                c.insert_json5(key, value)
                    .map_err(|e| SessionError::Override {
                        entry: format!("{key}={value}"),
                        reason: e.to_string(),
                    })?;
            }
            c
        }
    };
    for entry in var("ZENOH_CONFIG_OVERRIDE")
        .unwrap_or_default()
        .split(';')
        .map(str::trim)
        .filter(|e| !e.is_empty())
    {
        let bad = |reason: String| SessionError::Override {
            entry: entry.to_string(),
            reason,
        };
        let (key, value) = entry
            .split_once('=')
            .ok_or_else(|| bad("not key=value".into()))?;
        config
            .insert_json5(key.trim(), value.trim())
            .map_err(|e| bad(e.to_string()))?;
    }
    Ok(config)
}

/// What `ZENOH_ROUTER_CHECK_ATTEMPTS` asks for, as rmw_zenoh reads it: unset means one
/// check, 0 means wait until a router is there, a negative number means no check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RouterCheck {
    Skip,
    Attempts(u64),
    Forever,
}

pub fn router_check(var: impl Fn(&str) -> Option<String>) -> Result<RouterCheck, SessionError> {
    let Some(raw) = var("ZENOH_ROUTER_CHECK_ATTEMPTS").filter(|s| !s.trim().is_empty()) else {
        return Ok(RouterCheck::Attempts(1));
    };
    match raw.trim().parse::<i64>() {
        Ok(n) if n < 0 => Ok(RouterCheck::Skip),
        Ok(0) => Ok(RouterCheck::Forever),
        Ok(n) => Ok(RouterCheck::Attempts(n.unsigned_abs())),
        Err(_) => Err(SessionError::BadAttempts(raw)),
    }
}

/// Whether the session sees a router now.
fn has_router(session: &Session) -> bool {
    session.info().routers_zid().wait().next().is_some()
}

/// Looks for the router as `check` says, a second apart, and says in one line when there is
/// none. The session keeps trying to connect on its own either way; nothing here fails.
pub fn wait_for_router(session: &Session, check: RouterCheck) {
    let attempts = match check {
        RouterCheck::Skip => return,
        RouterCheck::Attempts(n) => n,
        RouterCheck::Forever => u64::MAX,
    };
    for attempt in 0..attempts {
        if has_router(session) {
            return;
        }
        if attempt + 1 < attempts {
            std::thread::sleep(Duration::from_secs(1));
        }
    }
    if !has_router(session) {
        eprintln!(
            "kpe_node: no Zenoh router reached (start one with `ros2 run rmw_zenoh_cpp rmw_zenohd`); \
             the node runs and keeps trying to connect"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(pairs: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| {
            pairs
                .iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn the_default_connects_to_the_local_router() {
        let c = open_session_config(env(&[])).expect("default config");
        let json = format!("{c}");
        assert!(json.contains("tcp/localhost:7447"), "{json}");
        assert_eq!(c.mode(), &Some(zenoh::config::WhatAmI::Peer));
    }

    #[test]
    fn overrides_apply_and_bad_ones_are_one_line_errors() {
        let c = open_session_config(env(&[(
            "ZENOH_CONFIG_OVERRIDE",
            r#"mode="client"; connect/endpoints=["tcp/127.0.0.1:7448"]"#,
        )]))
        .expect("overrides");
        assert_eq!(c.mode(), &Some(zenoh::config::WhatAmI::Client));
        assert!(format!("{c}").contains("tcp/127.0.0.1:7448"));
        let e = open_session_config(env(&[("ZENOH_CONFIG_OVERRIDE", "mode")])).unwrap_err();
        assert!(e.to_string().contains("not key=value"), "{e}");
        let e =
            open_session_config(env(&[("ZENOH_CONFIG_OVERRIDE", "no/such/key=1")])).unwrap_err();
        assert!(
            e.to_string().starts_with("ZENOH_CONFIG_OVERRIDE entry"),
            "{e}"
        );
        let e = open_session_config(env(&[("ZENOH_SESSION_CONFIG_URI", "/nonexistent.json5")]))
            .unwrap_err();
        assert!(e.to_string().contains("/nonexistent.json5"), "{e}");
    }

    #[test]
    fn router_check_attempts_read_as_rmw_zenoh_reads_them() {
        let check = |v: &str| router_check(env(&[("ZENOH_ROUTER_CHECK_ATTEMPTS", v)]));
        assert_eq!(router_check(env(&[])).ok(), Some(RouterCheck::Attempts(1)));
        assert_eq!(check("0").ok(), Some(RouterCheck::Forever));
        assert_eq!(check("-1").ok(), Some(RouterCheck::Skip));
        assert_eq!(check("3").ok(), Some(RouterCheck::Attempts(3)));
        assert!(check("many").is_err());
    }
}
