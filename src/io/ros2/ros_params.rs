//! Our parameters as ROS 2 parameters: value conversion, and which ones a running node can
//! take. Pure functions, so the rules are tested without a DDS participant.

use ros2_client::ParameterValue;
use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, Reliability};
use serde_yaml::Value;

use super::graph::{publisher_qos, subscription_qos};
use crate::config::{
    Endpoint, Kind, PARAMETERS, Parameters, QOS_OVERRIDE_PREFIX, override_name,
    parse_override_name, spec,
};
use ros2_client::parameters::{NumericRange, ParameterDescriptor, ParameterType};

pub fn to_ros(v: &Value) -> ParameterValue {
    match v {
        Value::Bool(b) => ParameterValue::Boolean(*b),
        Value::Number(n) if n.is_i64() || n.is_u64() => {
            ParameterValue::Integer(n.as_i64().unwrap_or(i64::MAX))
        }
        Value::Number(n) => ParameterValue::Double(n.as_f64().unwrap_or(f64::NAN)),
        Value::String(s) => ParameterValue::String(s.clone()),
        Value::Sequence(items) => {
            ParameterValue::DoubleArray(items.iter().filter_map(Value::as_f64).collect())
        }
        _ => ParameterValue::NotSet,
    }
}

fn from_ros(v: &ParameterValue) -> Option<Value> {
    Some(match v {
        ParameterValue::Boolean(b) => Value::Bool(*b),
        ParameterValue::Integer(i) => Value::Number((*i).into()),
        ParameterValue::Double(d) => Value::Number((*d).into()),
        ParameterValue::String(s) => Value::String(s.clone()),
        ParameterValue::DoubleArray(d) => {
            Value::Sequence(d.iter().map(|x| Value::Number((*x).into())).collect())
        }
        _ => return None,
    })
}

/// Every parameter with its current value, as the node declares them, then the
/// `qos_overrides.*` of `endpoints` with their effective values.
pub fn declared(p: &Parameters, endpoints: &[(String, Endpoint)]) -> Vec<(String, ParameterValue)> {
    let mut v: Vec<(String, ParameterValue)> = PARAMETERS
        .iter()
        .map(|s| (s.name.to_string(), to_ros(&(s.field)(p).to_yaml())))
        .collect();
    for (topic, endpoint) in endpoints {
        let qos = match endpoint {
            Endpoint::Subscription => subscription_qos(p, topic),
            Endpoint::Publisher => publisher_qos(p, topic),
        };
        for (policy, value) in effective(&qos) {
            v.push((override_name(topic, *endpoint, policy), value));
        }
    }
    v
}

/// What `describe_parameters` says of `name`: the table's text, its accepted values, its
/// range and whether only start-up sets it (`read_only`, as rclcpp marks such parameters);
/// a `qos_overrides.*` is read-only. The type is filled in from the value by ros2-client.
pub fn descriptor(name: &str) -> ParameterDescriptor {
    let mut d = ParameterDescriptor {
        name: name.to_string(),
        param_type: ParameterType::NotSet,
        description: String::new(),
        additional_constraints: String::new(),
        read_only: true,
        dynamic_typing: false,
        range: NumericRange::NotSpecified,
    };
    let Some(row) = spec(name) else {
        d.description = "QoS override of one endpoint, as rclcpp reads it; start-up only".into();
        d.additional_constraints = "see the README's Topics section".into();
        return d;
    };
    d.description = row.doc.to_string();
    d.additional_constraints = format!("accepts {}", row.accepts());
    d.read_only = row.startup_only;
    d.range = match row.kind {
        Kind::Int { min, max } => NumericRange::IntegerRange {
            from_value: i64::try_from(min).unwrap_or(i64::MAX),
            to_value: i64::try_from(max).unwrap_or(i64::MAX),
            step: 1,
        },
        Kind::Float { min, max, .. } => NumericRange::FloatingPointRange {
            from_value: min,
            to_value: if max.is_finite() { max } else { f64::MAX },
            step: 0.0,
        },
        _ => NumericRange::NotSpecified,
    };
    d
}

/// A `qos_overrides.*` set: its effective value (what the node declared) is accepted, any
/// other refused, as these are read at start-up only.
fn apply_qos_override(
    p: &Parameters,
    name: &str,
    value: &ParameterValue,
) -> Result<Parameters, String> {
    let Ok((topic, endpoint, policy)) = parse_override_name(name) else {
        return Err(format!("{name} is not a parameter of this node"));
    };
    let qos = match endpoint {
        Endpoint::Subscription => subscription_qos(p, topic),
        Endpoint::Publisher => publisher_qos(p, topic),
    };
    let current = effective(&qos)
        .into_iter()
        .find(|(k, _)| *k == policy)
        .map(|(_, v)| v);
    match current {
        Some(v) if &v == value => Ok(p.clone()),
        Some(_) => Err(format!(
            "{name} takes effect only at start-up: restart the node (with -p {name}:=...) to change it"
        )),
        None => Err(format!("{name} is not a parameter of this node")),
    }
}

/// The four overridable policies of a profile, as rclcpp names their values.
fn effective(q: &QosProfile) -> [(&'static str, ParameterValue); 4] {
    let s = |x: &str| ParameterValue::String(x.to_string());
    let (history, depth) = match q.history {
        History::KeepLast { depth } => ("keep_last", depth as i64),
        History::KeepAll => ("keep_all", 0),
    };
    [
        (
            "reliability",
            s(match q.reliability {
                Reliability::BestEffort => "best_effort",
                Reliability::Reliable { .. } => "reliable",
            }),
        ),
        (
            "durability",
            s(match q.durability {
                Durability::Volatile => "volatile",
                _ => "transient_local",
            }),
        ),
        ("history", s(history)),
        ("depth", ParameterValue::Integer(depth)),
    ]
}

/// `p` with `name` set to `value`, checked as at start-up; `Err` is the reason given to
/// `ros2 param set`.
pub fn apply(p: &Parameters, name: &str, value: &ParameterValue) -> Result<Parameters, String> {
    if name.starts_with(QOS_OVERRIDE_PREFIX) {
        return apply_qos_override(p, name, value);
    }
    let Some(row) = spec(name) else {
        return Err(format!("{name} is not a parameter of this node"));
    };
    // Setting a value it already has is always fine (the node's own declarations do that).
    if p.get(name).map(|v| to_ros(&v)).as_ref() == Some(value) {
        return Ok(p.clone());
    }
    if row.startup_only {
        return Err(format!(
            "{name} takes effect only at start-up: restart the node (with -p {name}:=...) to change it"
        ));
    }
    let v = from_ros(value).ok_or_else(|| format!("{name}: unsupported value type {value:?}"))?;
    let mut next = p.clone();
    next.set(name, &v).map_err(|e| e.to_string())?;
    next.validate().map_err(|e| e.to_string())?;
    Ok(next)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn descriptors_carry_the_tables_text_range_and_read_only() {
        let d = descriptor("num_frequencies");
        assert!(!d.read_only && !d.description.is_empty(), "{d:?}");
        assert!(
            matches!(
                d.range,
                NumericRange::IntegerRange {
                    from_value: 1,
                    to_value: 16,
                    ..
                }
            ),
            "{d:?}"
        );
        let t = descriptor("topics.image");
        assert!(
            t.read_only && matches!(t.range, NumericRange::NotSpecified),
            "{t:?}"
        );
        let r = descriptor("roi.scale");
        assert!(
            matches!(r.range, NumericRange::FloatingPointRange { .. }),
            "{r:?}"
        );
        assert!(descriptor("qos_overrides./a.subscription.depth").read_only);
    }

    #[test]
    fn qos_overrides_are_declared_with_effective_values_and_read_at_start_up_only() {
        let mut p = Parameters::default();
        let name = "qos_overrides./camera/camera_info.subscription.reliability";
        p.set_from_str(name, "reliable").expect("override");
        p.set_from_str(
            "qos_overrides./camera/camera_info.subscription.durability",
            "transient_local",
        )
        .expect("durability");
        let endpoints = [
            ("/camera/camera_info".to_string(), Endpoint::Subscription),
            ("/detections".to_string(), Endpoint::Subscription),
            ("/kpe/encodings".to_string(), Endpoint::Publisher),
        ];
        let d = declared(&p, &endpoints);
        let value = |n: &str| d.iter().find(|(k, _)| k == n).map(|(_, v)| v.clone());
        let s = |x: &str| Some(ParameterValue::String(x.into()));
        assert_eq!(value(name), s("reliable"));
        assert_eq!(
            value("qos_overrides./camera/camera_info.subscription.durability"),
            s("transient_local")
        );
        // Without overrides, the qos.* defaults: sensor_data inputs, a reliable output.
        assert_eq!(
            value("qos_overrides./detections.subscription.reliability"),
            s("best_effort")
        );
        assert_eq!(
            value("qos_overrides./detections.subscription.depth"),
            Some(ParameterValue::Integer(i64::from(p.qos_input_depth)))
        );
        assert_eq!(
            value("qos_overrides./kpe/encodings.publisher.reliability"),
            s("reliable")
        );
        assert_eq!(d.len(), PARAMETERS.len() + 12);
        let e = apply(&p, name, &ParameterValue::String("best_effort".into())).unwrap_err();
        assert!(e.contains("start-up"), "{e}");
        // The node's own declarations (the effective values) are accepted.
        for (n, v) in &d {
            assert!(apply(&p, n, v).is_ok(), "{n}: {v:?}");
        }
        let qos = subscription_qos(&p, "/camera/camera_info");
        assert!(matches!(qos.reliability, Reliability::Reliable { .. }));
        assert_eq!(qos.durability, Durability::TransientLocal);
        assert!(matches!(
            subscription_qos(&p, "/detections").reliability,
            Reliability::BestEffort
        ));
    }

    #[test]
    fn runtime_sets_are_checked_and_start_up_ones_refused() {
        let p = Parameters::default();
        let q = apply(&p, "num_frequencies", &ParameterValue::Integer(6)).expect("valid");
        assert_eq!(q.encoding.num_frequencies, 6);
        let e = apply(&p, "num_frequencies", &ParameterValue::Integer(17)).unwrap_err();
        assert!(e.contains("num_frequencies"), "{e}");
        let e = apply(&p, "topics.output", &ParameterValue::String("/x".into())).unwrap_err();
        assert!(e.contains("start-up"), "{e}");
        let e = apply(&p, "no_such", &ParameterValue::Integer(1)).unwrap_err();
        assert!(e.contains("not a parameter"), "{e}");
        let e = apply(&p, "encoding", &ParameterValue::String("camconv".into())).unwrap_err();
        assert!(e.contains("camconv"), "{e}");
        assert_eq!(declared(&p, &[]).len(), PARAMETERS.len());
    }
}
