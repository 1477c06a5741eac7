//! ROS 2 parameter files: `node_name: ros__parameters: {...}` and `/**: ros__parameters:`.
//!
//! Nested maps become dotted names, as rclcpp does. Sections for other nodes are ignored;
//! `/**` applies first, then the node's own section, so the node's values win.

use std::path::Path;

use serde_yaml::{Mapping, Value};
use thiserror::Error;

use super::param_types::ParamError;
use super::parameters::Parameters;

#[derive(Debug, Error)]
pub enum ParamsFileError {
    #[error("cannot read parameter file {path}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("parameter file {path} is not valid YAML: {message}")]
    Yaml { path: String, message: String },
    #[error("parameter file {path}: {message}")]
    Layout { path: String, message: String },
    #[error("parameter file {path}")]
    Param { path: String, source: ParamError },
}

/// Reads a parameter file and applies the sections matching the node (full name with
/// namespace, e.g. `/cam/kpe_encoder`, or the bare name).
pub fn load_params_file(
    path: &Path,
    node: &str,
    namespace: &str,
    p: &mut Parameters,
) -> Result<(), ParamsFileError> {
    let text = super::read_text_file(path).map_err(|source| ParamsFileError::Read {
        path: path.display().to_string(),
        source,
    })?;
    parse_params_file(&text, &path.display().to_string(), node, namespace, p)
}

pub fn parse_params_file(
    text: &str,
    path: &str,
    node: &str,
    namespace: &str,
    p: &mut Parameters,
) -> Result<(), ParamsFileError> {
    let layout = |message: String| ParamsFileError::Layout {
        path: path.to_string(),
        message,
    };
    let doc: Value = serde_yaml::from_str(text).map_err(|e| ParamsFileError::Yaml {
        path: path.to_string(),
        message: e.to_string(),
    })?;
    let Value::Mapping(top) = doc else {
        return Err(layout("expected a map of node names at the top".into()));
    };
    let ns = namespace.trim_end_matches('/');
    let full = format!("{ns}/{node}");
    let matches_node = |key: &str| {
        key == node
            || key == full
            || key == full.trim_start_matches('/')
            || key == format!("/{node}") && ns.is_empty()
    };
    // Wildcards first, then the node's own sections.
    for pass in 0..2 {
        for (key, section) in &top {
            let Some(key) = key.as_str() else { continue };
            let wildcard = key == "/**" || key == "**";
            if (pass == 0) != wildcard || (!wildcard && !matches_node(key)) {
                continue;
            }
            let params = section
                .as_mapping()
                .and_then(|m| m.get("ros__parameters"))
                .and_then(Value::as_mapping)
                .ok_or_else(|| layout(format!("section {key:?} has no 'ros__parameters' map")))?;
            let mut flat = Vec::new();
            flatten("", params, &mut flat);
            for (name, value) in flat {
                match p.set(&name, value) {
                    Ok(()) => {}
                    // A shared `/**` section may carry other nodes' parameters.
                    Err(e) if wildcard && e.message == super::NO_SUCH_PARAMETER => {}
                    Err(source) => {
                        return Err(ParamsFileError::Param {
                            path: path.to_string(),
                            source,
                        });
                    }
                }
            }
        }
    }
    Ok(())
}

fn flatten<'a>(prefix: &str, m: &'a Mapping, out: &mut Vec<(String, &'a Value)>) {
    for (k, v) in m {
        let key = match k {
            Value::String(s) => s.clone(),
            other => serde_yaml::to_string(other)
                .unwrap_or_default()
                .trim()
                .to_string(),
        };
        let name = if prefix.is_empty() {
            key
        } else {
            format!("{prefix}.{key}")
        };
        match v {
            Value::Mapping(inner) => flatten(&name, inner, out),
            _ => out.push((name, v)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nested_and_wildcard_sections() {
        let text = "/**:\n  ros__parameters:\n    num_frequencies: 6\n    other_nodes_param: 1\n\
                    kpe_encoder:\n  ros__parameters:\n    mode: both\n    dense:\n      height: 12\n      width: 16\n\
                    someone_else:\n  ros__parameters:\n    mode: dense\n";
        let mut p = Parameters::default();
        parse_params_file(text, "t.yaml", "kpe_encoder", "", &mut p).unwrap();
        assert_eq!(p.encoding.num_frequencies, 6);
        assert_eq!(p.mode, super::super::Mode::Both);
        assert_eq!((p.encoding.dense.height, p.encoding.dense.width), (12, 16));
    }

    #[test]
    fn errors_name_file_and_parameter() {
        let mut p = Parameters::default();
        let e = parse_params_file(
            "kpe_encoder:\n  ros__parameters:\n    dense:\n      height: 0\n",
            "f.yaml",
            "kpe_encoder",
            "",
            &mut p,
        )
        .unwrap_err();
        let line = format!("{:#}", anyhow::Error::from(e));
        assert!(
            line.contains("f.yaml") && line.contains("dense.height"),
            "{line}"
        );
        assert!(parse_params_file("[1, 2]", "f.yaml", "kpe_encoder", "", &mut p).is_err());
        assert!(parse_params_file("kpe_encoder: 3", "f.yaml", "kpe_encoder", "", &mut p).is_err());
        assert!(parse_params_file(":\n:-", "f.yaml", "kpe_encoder", "", &mut p).is_err());
    }
}
