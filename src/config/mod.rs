//! Configuration: the node's parameters (SPEC §5), ROS 2 parameter files, `--ros-args`, and
//! calibration YAML files. Every value is checked here, once, with an error naming the
//! parameter and the allowed range; the rest of the program can trust what it gets.

mod calibration;
mod param_types;
mod param_value;
mod parameter_docs;
mod parameter_table;
mod parameters;
mod params_file;
mod qos_overrides;
mod ros_args;
mod text_file;

pub use crate::pipeline::{CameraInfoPolicy, Mode};
pub use calibration::{CalibrationFileError, load_calibration, parse_calibration};
pub use param_types::{NO_SUCH_PARAMETER, OutputHistory, ParamError, QosInput};
pub use param_value::{Choice, Kind, ParamValue, TextRule};
pub use parameter_docs::{default_yaml, markdown_table};
pub use parameter_table::{PARAMETERS, ParamSpec, parameter_names, spec};
pub use parameters::Parameters;
pub use params_file::{ParamsFileError, load_params_file, parse_params_file};
pub use qos_overrides::{
    Endpoint, POLICIES, PREFIX as QOS_OVERRIDE_PREFIX, QosOverride, QosOverrides, override_name,
    parse_override_name,
};
pub use ros_args::{RosArgs, RosArgsError, split_ros_args};
pub use text_file::{MAX_TEXT_FILE_BYTES, read_text_file};

use std::path::PathBuf;

use thiserror::Error;

/// The node's default name (SPEC §5).
pub const NODE_NAME: &str = "kpe_encoder";

/// A configuration error: always a usage error (exit code 2).
#[derive(Debug, Error)]
pub enum ConfigError {
    #[error(transparent)]
    RosArgs(#[from] RosArgsError),
    #[error(transparent)]
    ParamsFile(#[from] ParamsFileError),
    #[error(transparent)]
    Param(#[from] ParamError),
}

/// Parameters from defaults, then parameter files (those given outside `--ros-args` first),
/// then `-p` assignments, then the cross-checks.
pub fn resolve_parameters(
    ros: &RosArgs,
    extra_files: &[PathBuf],
) -> Result<Parameters, ConfigError> {
    resolve_parameters_over(Parameters::default(), ros, extra_files)
}

/// As [`resolve_parameters`], over a front end's own defaults (`Parameters::replay_defaults`).
pub fn resolve_parameters_over(
    base: Parameters,
    ros: &RosArgs,
    extra_files: &[PathBuf],
) -> Result<Parameters, ConfigError> {
    let mut p = base;
    let node = ros.node_name.as_deref().unwrap_or(NODE_NAME);
    let ns = ros.namespace.as_deref().unwrap_or("");
    for f in extra_files.iter().chain(&ros.params_files) {
        load_params_file(f, node, ns, &mut p)?;
    }
    for (name, value) in &ros.params {
        p.set_from_str(name, value)?;
    }
    p.validate()?;
    Ok(p)
}
