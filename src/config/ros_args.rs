//! `--ros-args ... [--]`: remaps, parameters and parameter files, as rcl parses them.
//!
//! Written by hand because no crate implements rcl's argument grammar; clap handles
//! everything outside the `--ros-args` blocks.

use std::path::PathBuf;

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum RosArgsError {
    #[error("--ros-args: {flag} needs a value")]
    MissingValue { flag: String },
    #[error("--ros-args: expected name:=value after {flag}, got {got:?}")]
    BadAssignment { flag: String, got: String },
    #[error("--ros-args: unknown argument {0:?}")]
    Unknown(String),
}

/// What the `--ros-args` blocks of a command line said.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    /// Topic remaps `from -> to`, in order.
    pub remaps: Vec<(String, String)>,
    pub node_name: Option<String>,
    /// `--enclave` / `-e`: the SROS2 enclave (`ROS_SECURITY_ENCLAVE_OVERRIDE` wins over it).
    pub enclave: Option<String>,
    pub namespace: Option<String>,
    /// `-p name:=value`, in order; applied after parameter files.
    pub params: Vec<(String, String)>,
    pub params_files: Vec<PathBuf>,
    pub log_level: Option<String>,
}

impl RosArgs {
    /// Applies the remaps to a topic name (exact match, then relative to the namespace).
    pub fn remap(&self, topic: &str) -> String {
        for (from, to) in &self.remaps {
            if from == topic || from.trim_start_matches('/') == topic.trim_start_matches('/') {
                return to.clone();
            }
        }
        topic.to_string()
    }
}

fn assignment(flag: &str, s: &str) -> Result<(String, String), RosArgsError> {
    match s.split_once(":=") {
        Some((k, v)) if !k.is_empty() => Ok((k.to_string(), v.to_string())),
        _ => Err(RosArgsError::BadAssignment {
            flag: flag.to_string(),
            got: s.to_string(),
        }),
    }
}

/// Splits `argv` (without the program name) into the arguments for clap and the parsed
/// `--ros-args` blocks. A block runs to a closing `--` or the end.
pub fn split_ros_args(argv: &[String]) -> Result<(Vec<String>, RosArgs), RosArgsError> {
    let mut rest = Vec::new();
    let mut ros = RosArgs::default();
    let mut it = argv.iter();
    while let Some(arg) = it.next() {
        if arg != "--ros-args" {
            rest.push(arg.clone());
            continue;
        }
        while let Some(a) = it.next() {
            let mut value = |flag: &str| {
                it.next()
                    .cloned()
                    .ok_or_else(|| RosArgsError::MissingValue {
                        flag: flag.to_string(),
                    })
            };
            match a.as_str() {
                "--" => break,
                "--ros-args" => {}
                "-r" | "--remap" => {
                    let (from, to) = assignment(a, &value(a)?)?;
                    match from.as_str() {
                        "__node" | "__name" => ros.node_name = Some(to),
                        "__ns" => ros.namespace = Some(to),
                        _ => ros.remaps.push((from, to)),
                    }
                }
                "-p" | "--param" => {
                    let kv = assignment(a, &value(a)?)?;
                    ros.params.push(kv);
                }
                "--params-file" => ros.params_files.push(PathBuf::from(value(a)?)),
                "--log-level" => ros.log_level = Some(value(a)?),
                "-e" | "--enclave" => ros.enclave = Some(value(a)?),
                "--disable-rosout-logs"
                | "--enable-rosout-logs"
                | "--disable-stdout-logs"
                | "--enable-stdout-logs"
                | "--disable-external-lib-logs" => {}
                other => return Err(RosArgsError::Unknown(other.to_string())),
            }
        }
    }
    Ok((rest, ros))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn splits_blocks_and_parses_them() {
        let (rest, ros) = split_ros_args(&v(
            "replay in.mcap --ros-args -r __node:=enc -r __ns:=/cam -r /detections:=/det -p mode:=both --params-file p.yaml -- --out o.mcap",
        ))
        .unwrap();
        assert_eq!(rest, v("replay in.mcap --out o.mcap"));
        assert_eq!(ros.node_name.as_deref(), Some("enc"));
        assert_eq!(ros.namespace.as_deref(), Some("/cam"));
        assert_eq!(ros.remap("/detections"), "/det");
        assert_eq!(ros.params, vec![("mode".to_string(), "both".to_string())]);
        assert_eq!(ros.params_files, vec![PathBuf::from("p.yaml")]);
    }

    #[test]
    fn bad_blocks_are_errors() {
        assert!(split_ros_args(&v("--ros-args -p")).is_err());
        assert!(split_ros_args(&v("--ros-args -p novalue")).is_err());
        assert!(split_ros_args(&v("--ros-args --bogus")).is_err());
    }
}
