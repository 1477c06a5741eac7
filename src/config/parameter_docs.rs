//! The parameter table as people read it: the README's Markdown table and the commented
//! `launch-configs/params/default.yaml`. Tests compare both files with these texts, so the
//! docs cannot drift from the code; `KPE_BLESS=1 cargo test --release --test parameters`
//! rewrites them.

use super::parameter_table::{PARAMETERS, ParamSpec};
use super::parameters::Parameters;

fn yaml_scalar(v: &serde_yaml::Value) -> String {
    if v.is_sequence() {
        return super::param_value::shown(v);
    }
    match serde_yaml::to_string(v) {
        Ok(s) => s.trim_end().to_string(),
        Err(_) => "~".into(),
    }
}

fn default_of(s: &ParamSpec) -> String {
    yaml_scalar(&(s.field)(&Parameters::default()).to_yaml())
}

/// The README's parameter table (GitHub Markdown).
pub fn markdown_table() -> String {
    let mut out = String::from("| parameter | accepts | default | |\n|---|---|---|---|\n");
    for s in PARAMETERS {
        let mark = if s.startup_only { "start-up. " } else { "" };
        let default = match default_of(s).as_str() {
            "''" => "\"\"".to_string(),
            d => d.to_string(),
        };
        out.push_str(&format!(
            "| `{}` | {} | `{}` | {mark}{} |\n",
            s.name,
            s.accepts(),
            default,
            s.doc
        ));
    }
    out
}

const YAML_PREAMBLE: &str = "\
# Every kpe_node parameter at its default value (SPEC section 5), written from the parameter
# table in src/config/parameter_table.rs. Copy it and change what you need; a parameter left
# out keeps its default. Nested names are dotted in ROS 2: `dense: {height: 7}` here is
# `-p dense.height:=7` on the command line. \"start-up\" parameters are fixed while the node
# runs (ros2 param set refuses them).
kpe_encoder:
  ros__parameters:
";

/// `launch-configs/params/default.yaml`: every parameter at its default, nested by its
/// dotted name, each under a comment with what it accepts and what it does.
pub fn default_yaml() -> String {
    let mut out = String::from(YAML_PREAMBLE);
    let mut open: Vec<&str> = Vec::new();
    for s in PARAMETERS {
        let mut path: Vec<&str> = s.name.split('.').collect();
        let leaf = path.pop().unwrap_or(s.name);
        let common = open.iter().zip(&path).take_while(|(a, b)| a == b).count();
        open.truncate(common);
        for part in &path[common..] {
            out.push_str(&format!("{}{part}:\n", indent(open.len())));
            open.push(part);
        }
        let pad = indent(open.len());
        let mark = if s.startup_only { " start-up." } else { "" };
        out.push_str(&format!(
            "{pad}# {}.{mark} {}\n",
            s.accepts().replace("\\|", "|"),
            s.doc
        ));
        out.push_str(&format!("{pad}{leaf}: {}\n", default_of(s)));
    }
    out
}

fn indent(depth: usize) -> String {
    " ".repeat(4 + 2 * depth)
}
