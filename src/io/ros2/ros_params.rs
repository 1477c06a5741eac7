//! Our parameters as ROS 2 parameters: value conversion, and which ones a running node can
//! take. Pure functions, so the rules are tested without a DDS participant.

use ros2_client::ParameterValue;
use serde_yaml::Value;

use crate::config::{PARAMETERS, Parameters, spec};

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

/// Every parameter with its current value, as the node declares them.
pub fn declared(p: &Parameters) -> Vec<(&'static str, ParameterValue)> {
    PARAMETERS
        .iter()
        .map(|s| (s.name, to_ros(&(s.field)(p).to_yaml())))
        .collect()
}

/// `p` with `name` set to `value`, checked as at start-up; `Err` is the reason given to
/// `ros2 param set`.
pub fn apply(p: &Parameters, name: &str, value: &ParameterValue) -> Result<Parameters, String> {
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
        assert_eq!(declared(&p).len(), PARAMETERS.len());
    }
}
