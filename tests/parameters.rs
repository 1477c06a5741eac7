//! The parameter table against everything that shows it: `launch-configs/params/default.yaml`
//! and the README's table are the table's own texts (`KPE_BLESS=1` rewrites them), the
//! defaults are SPEC section 5's, and the parameter services refuse exactly the start-up
//! ones (the running node's services, over DDS, are checked in `ros2_node.rs`).

mod common;

use std::path::PathBuf;

use kpe_node::config::{
    Kind, PARAMETERS, ParamSpec, Parameters, TextRule, default_yaml, markdown_table,
};
use kpe_node::io::ros2::ros_params;
use serde_yaml::Value;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn bless() -> bool {
    std::env::var_os("KPE_BLESS").is_some()
}

fn disagree(path: &str, got: &str, want: &str) -> ! {
    panic!(
        "{path} disagrees with the parameter table; rerun with KPE_BLESS=1 to rewrite it.\n--- file\n{got}\n--- table\n{want}"
    );
}

#[test]
fn default_yaml_is_the_tables() {
    let path = "launch-configs/params/default.yaml";
    let got = std::fs::read_to_string(repo(path)).expect("read");
    let want = default_yaml();
    if got != want {
        if !bless() {
            disagree(path, &got, &want);
        }
        std::fs::write(repo(path), &want).expect("write");
    }
    // And it loads back to the defaults.
    let mut p = Parameters::default();
    p.encoding.num_frequencies = 9;
    kpe_node::config::load_params_file(&repo(path), "kpe_encoder", "", &mut p).expect("loads");
    assert_eq!(p, Parameters::default());
}

#[test]
fn readme_table_is_the_tables() {
    let (path, begin, end) = (
        "README.md",
        "<!-- parameter table: begin -->\n",
        "<!-- parameter table: end -->",
    );
    let text = std::fs::read_to_string(repo(path)).expect("read");
    let (Some(a), Some(b)) = (text.find(begin), text.find(end)) else {
        panic!("{path} lacks the markers {begin:?} .. {end:?}");
    };
    let (got, want) = (&text[a + begin.len()..b], markdown_table());
    if got != want {
        if !bless() {
            disagree(path, got, &want);
        }
        let new = format!("{}{want}{}", &text[..a + begin.len()], &text[b..]);
        std::fs::write(repo(path), new).expect("write");
    }
}

/// SPEC section 5's parameter block: `(name, default text)` of each line with a default.
fn spec_defaults() -> Vec<(String, String)> {
    let spec = std::fs::read_to_string(repo("docs/spec.md")).expect("docs/spec.md");
    let block = spec
        .split("Parameters (ROS 2 names")
        .nth(1)
        .and_then(|s| s.split("```").nth(1))
        .expect("SPEC's parameter block");
    let mut out = Vec::new();
    for line in block.lines().filter(|l| l.trim_end().ends_with(')')) {
        let Some(open) = line.rfind('(') else {
            continue;
        };
        let inner = &line[open + 1..line.trim_end().len() - 1];
        // "(kpe; camconv is dense-only)": the default, then a remark.
        let default = inner
            .split(';')
            .next()
            .unwrap_or_default()
            .trim()
            .to_string();
        let names: Vec<&str> = line[..open]
            .split_whitespace()
            .take_while(|w| {
                w.contains('.') || w.chars().all(|c| c.is_ascii_lowercase() || c == '_')
            })
            .collect();
        // "a, b  ... (x, y)": one default per name.
        let firsts: Vec<&str> = line[..open]
            .split("  ")
            .next()
            .unwrap_or_default()
            .split(',')
            .map(str::trim)
            .collect();
        let defaults: Vec<&str> = default.split(',').map(str::trim).collect();
        // "a, b 3 floats each ... (0,0,0 / 1,1,1)": a list default per name.
        let listed: Vec<&str> = line[..open]
            .split_whitespace()
            .scan(true, |more, w| {
                let take = *more;
                *more = w.ends_with(',');
                take.then(|| w.trim_end_matches(','))
            })
            .collect();
        let lists: Vec<String> = default.split(" / ").map(|d| format!("[{d}]")).collect();
        if listed.len() > 1 && listed.len() == lists.len() {
            for (n, d) in listed.iter().zip(lists) {
                out.push((n.to_string(), d));
            }
        } else if firsts.len() > 1 && firsts.len() == defaults.len() {
            for (n, d) in firsts.iter().zip(&defaults) {
                out.push((n.to_string(), d.to_string()));
            }
        } else if let Some(n) = names.first() {
            out.push((n.to_string(), default));
        }
    }
    out
}

fn spec_value(text: &str) -> Value {
    let mib = text
        .strip_suffix(" MiB")
        .and_then(|n| n.parse::<u64>().ok());
    let mpx = text
        .strip_suffix(" Mpx")
        .and_then(|n| n.parse::<u64>().ok());
    match (text, mib) {
        (_, Some(n)) => Value::Number((n << 20).into()),
        _ if mpx.is_some() => Value::Number(mpx.map_or(0, |n| n * 1_000_000).into()),
        ("\"\"", _) => Value::String(String::new()),
        _ => serde_yaml::from_str(text).expect("a YAML scalar"),
    }
}

fn same_value(a: &Value, b: &Value) -> bool {
    if let (Some(a), Some(b)) = (a.as_sequence(), b.as_sequence()) {
        return a.len() == b.len() && a.iter().zip(b).all(|(x, y)| same_value(x, y));
    }
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

#[test]
fn defaults_are_specs() {
    let spec = spec_defaults();
    let d = Parameters::default();
    let mut checked = 0;
    for (name, text) in &spec {
        let Some(row) = PARAMETERS.iter().find(|s| s.name == name) else {
            continue; // SPEC names a parameter the table does not have yet (see the issues).
        };
        let have = (row.field)(&d).to_yaml();
        assert!(
            same_value(&have, &spec_value(text)),
            "{name}: SPEC says {text}, the table {have:?}"
        );
        checked += 1;
    }
    // Every table parameter SPEC gives a default for was compared; only the table's own
    // additions (documented in the README) lack one.
    let extra: Vec<&str> = PARAMETERS
        .iter()
        .map(|s| s.name)
        .filter(|n| !spec.iter().any(|(s, _)| s == n) && !n.starts_with("topics."))
        .collect();
    // annotations.enabled is issue 17's (Foxglove), the qos depths issue 18's (faults on
    // the wire); SPEC's list does not have them yet.
    assert_eq!(
        extra,
        [
            "qos.input_depth",
            "qos.output_history",
            "qos.output_depth",
            "limits.max_message_bytes",
            "annotations.enabled"
        ],
        "parameters SPEC lacks"
    );
    assert_eq!(checked, PARAMETERS.len() - 4 - extra.len(), "{spec:?}");
}

/// A valid value of `row` other than its default, for probing the services.
fn other_value(row: &ParamSpec) -> Value {
    let d = (row.field)(&Parameters::default()).to_yaml();
    match row.kind {
        Kind::Bool => Value::Bool(!d.as_bool().expect("bool")),
        Kind::Int { min, max } => {
            let n = if d.as_u64() == Some(min) { max } else { min };
            Value::Number(n.into())
        }
        Kind::Float { .. } => Value::Number((d.as_f64().expect("number") + 1.5).into()),
        Kind::Triple { .. } => serde_yaml::from_str("[0.25, 0.5, 2.0]").expect("yaml"),
        Kind::Choice => {
            let choices = (row.field)(&Parameters::default()).choices();
            let other = choices
                .iter()
                .find(|c| Some(**c) != d.as_str())
                .expect("two choices");
            Value::String(other.to_string())
        }
        Kind::Text(TextRule::Topic) => Value::String("/kpe_probe".into()),
        Kind::Text(TextRule::FileUrlOrEmpty) => Value::String("file:///no/such.yaml".into()),
        Kind::Text(TextRule::ServiceName) => Value::String("kpe/probe".into()),
    }
}

#[test]
fn services_declare_every_parameter_and_refuse_exactly_the_start_up_ones() {
    let p = Parameters::default();
    let declared: Vec<String> = ros_params::declared(&p, &[])
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    let names: Vec<&str> = PARAMETERS.iter().map(|s| s.name).collect();
    assert_eq!(declared, names);
    let mut refused = 0;
    for row in PARAMETERS {
        let value = ros_params::to_ros(&other_value(row));
        let r = ros_params::apply(&p, row.name, &value);
        if row.startup_only {
            let e = r.expect_err(row.name);
            assert!(e.contains("start-up") && e.contains(row.name), "{e}");
            refused += 1;
        } else {
            let q = r.unwrap_or_else(|e| panic!("{}: {e}", row.name));
            assert_eq!(q.get(row.name), Some(other_value(row)), "{}", row.name);
        }
    }
    assert_eq!(
        refused,
        PARAMETERS.iter().filter(|s| s.startup_only).count()
    );
    assert!(refused >= 10, "{refused}");
}

#[test]
fn list_parameters_refuse_wrong_shapes_and_non_numbers() {
    for bad in [
        "[1.0, 2.0]",
        "[1, 2, 3, 4]",
        "0.5",
        "[a, 1, 2]",
        "[.nan, 1, 1]",
        "[1, 1, 0]",
    ] {
        let mut p = Parameters::default();
        let e = p.set_from_str("crops.std", bad).expect_err(bad).to_string();
        assert!(e.starts_with("parameter 'crops.std': "), "{bad}: {e}");
        assert!(!e.contains('\n'), "{e}");
    }
    let mut p = Parameters::default();
    p.set_from_str("crops.mean", "[0.485, 0.456, 0.406]")
        .expect("ImageNet mean");
    assert_eq!(p.crops_mean, [0.485, 0.456, 0.406]);
    // Integers are numbers too, as in a ROS 2 params file.
    p.set_from_str("crops.std", "[1, 2, 3]").expect("integers");
    assert_eq!(p.crops_std, [1.0, 2.0, 3.0]);
}

#[test]
fn bad_values_of_every_parameter_are_one_line_errors_naming_it() {
    let cases: Vec<(&str, Value)> = PARAMETERS
        .iter()
        .map(|row| {
            let bad = match row.kind {
                Kind::Bool => Value::String("maybe".into()),
                Kind::Int { max, .. } => Value::Number((max + 1).into()),
                Kind::Float { min, .. } => Value::Number((min - 1.0).into()),
                // The third value below the bound: one bad entry refuses the whole list.
                Kind::Triple { min, .. } if min.is_finite() => {
                    serde_yaml::from_str(&format!("[1.0, 1.0, {}]", min - 1.0)).expect("yaml")
                }
                Kind::Triple { .. } => serde_yaml::from_str("[1.0, .inf, 1.0]").expect("yaml"),
                Kind::Choice => Value::String("sideways".into()),
                Kind::Text(TextRule::Topic) => Value::String("no//topic".into()),
                Kind::Text(TextRule::FileUrlOrEmpty) => Value::String("http://x".into()),
                Kind::Text(TextRule::ServiceName) => Value::String(String::new()),
            };
            (row.name, bad)
        })
        .collect();
    assert_eq!(cases.len(), PARAMETERS.len());
    for (name, bad) in cases {
        let mut p = Parameters::default();
        let e = p.set(name, &bad).expect_err(name).to_string();
        assert!(e.starts_with(&format!("parameter '{name}': ")), "{e}");
        assert!(!e.contains('\n'), "{e}");
        assert_eq!(
            p,
            Parameters::default(),
            "{name}: a refused value changed nothing"
        );
    }
}
