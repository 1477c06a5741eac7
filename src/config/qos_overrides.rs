//! `qos_overrides.<topic>.<subscription|publisher>.<policy>`, as rclcpp reads them
//! (REP-2003 style: launch files and `ros2 param dump` carry them). Start-up parameters whose
//! names include a topic, so they live beside the table rather than in it. The topic is the
//! resolved one (after remapping); policies are reliability, durability, history and depth,
//! each defaulting to what the `qos.*` parameters give.

use std::collections::BTreeMap;

use serde_yaml::Value;

use super::param_types::{ParamError, err};

/// The prefix every override's name starts with.
pub const PREFIX: &str = "qos_overrides.";

/// Which endpoint of a topic an override is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Endpoint {
    Subscription,
    Publisher,
}

impl Endpoint {
    pub fn name(self) -> &'static str {
        match self {
            Endpoint::Subscription => "subscription",
            Endpoint::Publisher => "publisher",
        }
    }
}

/// The policies an override may set, in rclcpp's parameter names.
pub const POLICIES: [&str; 4] = ["reliability", "durability", "history", "depth"];

/// One endpoint's overrides; `None` keeps the `qos.*` default.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct QosOverride {
    pub reliable: Option<bool>,
    pub transient_local: Option<bool>,
    pub keep_all: Option<bool>,
    pub depth: Option<u32>,
}

impl QosOverride {
    fn set(&mut self, name: &str, policy: &str, v: &Value) -> Result<(), ParamError> {
        let text = || v.as_str().ok_or_else(|| err(name, "must be a string"));
        let pick = |a: &str, b: &str| -> Result<bool, ParamError> {
            match text()? {
                s if s == a => Ok(false),
                s if s == b => Ok(true),
                s => Err(err(name, format!("must be {a} | {b}, got {s:?}"))),
            }
        };
        match policy {
            "reliability" => self.reliable = Some(pick("best_effort", "reliable")?),
            "durability" => self.transient_local = Some(pick("volatile", "transient_local")?),
            "history" => self.keep_all = Some(pick("keep_last", "keep_all")?),
            "depth" => match v.as_u64() {
                Some(d @ 1..=10000) => self.depth = Some(d as u32),
                _ => {
                    return Err(err(
                        name,
                        format!("must be an integer in 1..=10000, got {v:?}"),
                    ));
                }
            },
            other => {
                return Err(err(
                    name,
                    format!(
                        "{other:?} is not a QoS policy kpe_node overrides ({})",
                        POLICIES.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    fn get(&self, policy: &str) -> Option<Value> {
        let s = |on: bool, a: &str, b: &str| Value::String(if on { b } else { a }.to_string());
        match policy {
            "reliability" => self.reliable.map(|r| s(r, "best_effort", "reliable")),
            "durability" => self
                .transient_local
                .map(|t| s(t, "volatile", "transient_local")),
            "history" => self.keep_all.map(|k| s(k, "keep_last", "keep_all")),
            "depth" => self.depth.map(|d| Value::Number(d.into())),
            _ => None,
        }
    }
}

/// Every override given, by topic and endpoint.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct QosOverrides(BTreeMap<(String, Endpoint), QosOverride>);

/// `(topic, endpoint, policy)` of an override's name.
pub fn parse_override_name(name: &str) -> Result<(&str, Endpoint, &str), ParamError> {
    let rest = name.strip_prefix(PREFIX).unwrap_or(name);
    let mut parts = rest.rsplitn(3, '.');
    let (policy, endpoint, topic) = (parts.next(), parts.next(), parts.next());
    let (Some(policy), Some(endpoint), Some(topic)) = (policy, endpoint, topic) else {
        return Err(err(
            name,
            "must be qos_overrides.<topic>.<subscription|publisher>.<policy>",
        ));
    };
    let endpoint = match endpoint {
        "subscription" => Endpoint::Subscription,
        "publisher" => Endpoint::Publisher,
        other => {
            return Err(err(
                name,
                format!("{other:?} is not subscription or publisher"),
            ));
        }
    };
    if !topic.starts_with('/') {
        return Err(err(
            name,
            "the topic must be fully qualified (start with /)",
        ));
    }
    Ok((topic, endpoint, policy))
}

impl QosOverrides {
    /// Sets one override from its full parameter name.
    pub fn set(&mut self, name: &str, v: &Value) -> Result<(), ParamError> {
        let (topic, endpoint, policy) = parse_override_name(name)?;
        let mut o = self.of(topic, endpoint);
        o.set(name, policy, v)?;
        self.0.insert((topic.to_string(), endpoint), o);
        Ok(())
    }

    /// The value an override was given, if it was.
    pub fn get(&self, name: &str) -> Option<Value> {
        let (topic, endpoint, policy) = parse_override_name(name).ok()?;
        self.0.get(&(topic.to_string(), endpoint))?.get(policy)
    }

    /// The overrides of one endpoint (all `None` when none were given).
    pub fn of(&self, topic: &str, endpoint: Endpoint) -> QosOverride {
        self.0
            .get(&(topic.to_string(), endpoint))
            .copied()
            .unwrap_or_default()
    }

    /// The topics overridden, with their endpoints.
    pub fn endpoints(&self) -> impl Iterator<Item = (&str, Endpoint)> {
        self.0.keys().map(|(t, e)| (t.as_str(), *e))
    }
}

/// The parameter name of `policy` for `topic`'s `endpoint`.
pub fn override_name(topic: &str, endpoint: Endpoint, policy: &str) -> String {
    format!("{PREFIX}{topic}.{}.{policy}", endpoint.name())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rclcpp_names_parse_and_read_back() {
        let mut o = QosOverrides::default();
        let name = "qos_overrides./camera/camera_info.subscription.reliability";
        o.set(name, &Value::String("reliable".into())).expect("set");
        o.set(
            "qos_overrides./camera/camera_info.subscription.depth",
            &Value::Number(5.into()),
        )
        .expect("depth");
        o.set(
            "qos_overrides./kpe/encodings.publisher.durability",
            &Value::String("transient_local".into()),
        )
        .expect("durability");
        assert_eq!(o.get(name), Some(Value::String("reliable".into())));
        let info = o.of("/camera/camera_info", Endpoint::Subscription);
        assert_eq!(
            (info.reliable, info.depth, info.keep_all),
            (Some(true), Some(5), None)
        );
        assert_eq!(
            o.of("/kpe/encodings", Endpoint::Publisher).transient_local,
            Some(true)
        );
        assert_eq!(
            o.of("/detections", Endpoint::Subscription),
            QosOverride::default()
        );
        assert_eq!(o.endpoints().count(), 2);
    }

    #[test]
    fn bad_overrides_name_what_is_wrong() {
        let mut o = QosOverrides::default();
        let s = |v: &str| Value::String(v.into());
        for (name, v, says) in [
            (
                "qos_overrides./a.subscription.reliability",
                s("sometimes"),
                "best_effort | reliable",
            ),
            (
                "qos_overrides./a.subscription.lifespan",
                s("1"),
                "not a QoS policy",
            ),
            (
                "qos_overrides./a.client.depth",
                Value::Number(1.into()),
                "subscription or publisher",
            ),
            (
                "qos_overrides.a.publisher.depth",
                Value::Number(1.into()),
                "fully qualified",
            ),
            (
                "qos_overrides./a.publisher.depth",
                Value::Number(0.into()),
                "1..=10000",
            ),
            (
                "qos_overrides.depth",
                Value::Number(1.into()),
                "qos_overrides.<topic>",
            ),
        ] {
            let e = o.set(name, &v).unwrap_err().to_string();
            assert!(e.contains(says), "{name}: {e}");
        }
        assert_eq!(o, QosOverrides::default());
    }
}
