//! `replay` and `read_encodings` (feature `replay`): a log through `kpe_node replay`'s own
//! code (`commands::replay::replay_file`, so each output is the bytes the command writes), and
//! the encodings of an output file as numpy arrays, for dataset-scale work (one log per task).

use std::path::PathBuf;

use kpe_node::commands::Failure;
use kpe_node::commands::replay::{ReplayOptions, limit_usize, replay_file};
use kpe_node::config::{Parameters, RosArgs};
use kpe_node::io::mcap::{InputLog, WriterOptions};
use kpe_node::msgs::{self, kpe_msgs::RoiEncodingArray};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::encoder::{parameters, shaped, value_error};

fn options() -> ReplayOptions {
    ReplayOptions {
        rate: None,
        delay: std::time::Duration::ZERO,
        passthrough: true,
        progress: false,
        publish: Default::default(),
        publish_inputs: false,
        output: WriterOptions::default(),
        start_offset: std::time::Duration::ZERO,
        topics: Vec::new(),
        clock_hz: None,
        loop_until: None,
    }
}

/// Replays `input` (an .mcap file or a rosbag2 folder) into `output` with `replay`'s
/// defaults and these parameters, as `kpe_node replay INPUT --out OUTPUT` does; returns the
/// counters.
#[pyfunction]
#[pyo3(signature = (input, output, params=None, params_file=None))]
pub fn replay<'py>(
    py: Python<'py>,
    input: PathBuf,
    output: PathBuf,
    params: Option<&Bound<'py, PyDict>>,
    params_file: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = parameters(Parameters::replay_defaults(), params, params_file)?;
    let done = py.detach(|| replay_file(&input, &output, &p, &RosArgs::default(), &options()));
    let s = done.map_err(|e| {
        let (Failure::Usage(why) | Failure::Runtime(why)) = e;
        PyRuntimeError::new_err(format!("{why:#}"))
    })?;
    let d = PyDict::new(py);
    d.set_item("messages_read", s.messages_read)?;
    d.set_item("frames_in", s.counters.frames_in)?;
    d.set_item("frames_out", s.counters.frames_out)?;
    d.set_item("rois_encoded", s.counters.rois_encoded)?;
    d.set_item("seconds", s.seconds)?;
    d.set_item("stopped_early", s.stopped_early)?;
    Ok(d)
}

/// The frames of `/kpe/encodings` in an output file, in log order: per frame a dict of its
/// stamp and the ROIs' arrays (`angles` (N, 10), `sparse` (N, S), `dense` (N, C*H*W) flat in
/// the file's layout, `regions` (N, 4)).
#[pyfunction]
#[pyo3(signature = (path, topic="/kpe/encodings"))]
pub fn read_encodings<'py>(
    py: Python<'py>,
    path: PathBuf,
    topic: &str,
) -> PyResult<Bound<'py, PyList>> {
    let log = InputLog::open(&path, limit_usize(Parameters::default().max_message_bytes))
        .map_err(value_error)?;
    let mut frames = Vec::new();
    let outcome = log.for_each_message(|m| {
        if m.channel.topic == topic {
            frames.push(msgs::decode::<RoiEncodingArray>(&m.data).map_err(|e| e.to_string())?);
        }
        Ok::<(), String>(())
    });
    outcome.map_err(value_error)?;
    let list = PyList::empty(py);
    for f in frames {
        let n = f.rois.len();
        let d = PyDict::new(py);
        d.set_item("stamp", (f.header.stamp.sec, f.header.stamp.nanosec))?;
        let flat = |g: &dyn Fn(&kpe_node::msgs::kpe_msgs::RoiEncoding) -> &[f32]| -> Vec<f32> {
            f.rois.iter().flat_map(|r| g(r).iter().copied()).collect()
        };
        let per = |v: &Vec<f32>| v.len().checked_div(n).unwrap_or(0);
        let (angles, sparse, dense) = (
            flat(&|r| &r.angles),
            flat(&|r| &r.sparse),
            flat(&|r| &r.dense),
        );
        let (ns, nd) = (per(&sparse), per(&dense));
        d.set_item("angles", shaped(py, angles, &[n, 10])?)?;
        d.set_item("sparse", shaped(py, sparse, &[n, ns])?)?;
        d.set_item("dense", shaped(py, dense, &[n, nd])?)?;
        let regions: Vec<f64> = f
            .rois
            .iter()
            .flat_map(|r| [r.x_min, r.y_min, r.x_max, r.y_max])
            .collect();
        d.set_item("regions", shaped(py, regions, &[n, 4])?)?;
        list.append(d)?;
    }
    Ok(list)
}
