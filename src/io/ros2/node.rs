//! `kpe_node run`: the ROS 2 node. Subscriptions feed the pipeline; ready frames go to
//! `/kpe/encodings` (and shared memory); `/diagnostics` at 1 Hz; parameters through
//! ros2-client's parameter services. Everything runs on one tokio thread, so the pipeline
//! needs no lock; parameter sets reach it through a small shared slot.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures::StreamExt;
use ros2_client::{NodeOptions, Publisher, Subscription, ros2::LogLevel as RosLogLevel, rosout};
use thiserror::Error;

use super::diagnostics::{DiagnosticsState, Snapshot};
use super::graph::{GraphError, RELIABLE_10, RosGraph, input_qos, topic_name, type_name};
use super::raw_cdr::RawCdr;
use super::ros_params;
use crate::config::{NODE_NAME, Parameters, RosArgs, load_calibration};
use crate::io::emit::emit_ready;
use crate::io::iceoryx2::{ShmError, ShmPublisher, ShmSettings};
use crate::msgs::RosMessage;
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::msgs::kpe_msgs::RoiEncodingArray;
use crate::msgs::sensor_msgs::{CameraInfo, Image};
use crate::msgs::std_msgs::Header;
use crate::msgs::vision_msgs::Detection2DArray;
use crate::pipeline::Pipeline;

/// How long outputs get to drain after the last frame on shutdown.
const SHUTDOWN_LINGER: Duration = Duration::from_millis(300);

#[derive(Debug, Error)]
pub enum NodeError {
    #[error(transparent)]
    Graph(#[from] GraphError),
    #[error(transparent)]
    Shm(#[from] ShmError),
    #[error("camera_info_url: {0}")]
    Calibration(String),
    #[error("{0}")]
    Runtime(String),
}

fn dds<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> NodeError + '_ {
    move |e| NodeError::Runtime(format!("{what}: {e:?}"))
}

/// Wall-clock time as a ROS stamp.
fn now_stamp() -> Time {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    Time {
        sec: d.as_secs().min(i32::MAX as u64) as i32,
        nanosec: d.subsec_nanos(),
    }
}

/// A parameter set accepted by the services, waiting for the loop to apply it.
#[derive(Debug, Default)]
struct ParamSlot {
    current: Parameters,
    pending: Option<Parameters>,
}

/// Where frames go, and what has gone there.
struct Outputs {
    shm: Option<ShmPublisher>,
    ros2: Option<Publisher<RawCdr>>,
    cdr: Vec<u8>,
    published: u64,
    start: Instant,
}

impl Outputs {
    fn emit(
        &mut self,
        pipeline: &mut Pipeline,
        diag: &mut DiagnosticsState,
    ) -> Result<(), NodeError> {
        let start = self.start;
        let (ros2, published) = (&self.ros2, &mut self.published);
        emit_ready(
            pipeline,
            self.shm.as_mut(),
            &mut self.cdr,
            |frame, bytes| {
                if let Some(p) = ros2 {
                    // A full send window loses this frame for a slow subscriber; it is not a stop.
                    if p.publish(RawCdr::from_encapsulated(bytes)).is_ok() {
                        *published += 1;
                    }
                }
                let now = start.elapsed().as_nanos() as u64;
                diag.record_latency(Duration::from_nanos(now.saturating_sub(frame.log_time)));
                Ok::<(), NodeError>(())
            },
        )?;
        Ok(())
    }
}

/// Runs the node until SIGINT or SIGTERM.
pub fn run(params: Parameters, ros: &RosArgs) -> Result<(), NodeError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| NodeError::Runtime(format!("tokio: {e}")))?;
    runtime.block_on(run_async(params, ros))
}

async fn run_async(params: Parameters, ros: &RosArgs) -> Result<(), NodeError> {
    let slot = Arc::new(Mutex::new(ParamSlot {
        current: params.clone(),
        pending: None,
    }));
    let mut options = NodeOptions::new().start_parameter_services(true);
    for (name, value) in ros_params::declared(&params) {
        options = options.declare_parameter(name, value);
    }
    let validator_slot = slot.clone();
    let action_slot = slot.clone();
    let options = options
        .parameter_validator(Box::new(move |name, value| {
            let s = validator_slot
                .lock()
                .map_err(|_| "node is shutting down".to_string())?;
            let base = s.pending.as_ref().unwrap_or(&s.current);
            ros_params::apply(base, name, value).map(|_| ())
        }))
        .parameter_set_action(Box::new(move |name, value| {
            let mut s = action_slot
                .lock()
                .map_err(|_| "node is shutting down".to_string())?;
            let base = s.pending.clone().unwrap_or_else(|| s.current.clone());
            let next = ros_params::apply(&base, name, value)?;
            s.pending = Some(next);
            Ok(())
        }));
    let mut graph = RosGraph::new(ros, NODE_NAME, options)?;
    let node = &mut graph.node;

    let topic = |name: &str, ty: &str, qos| -> Result<_, NodeError> {
        Ok((topic_name(&ros.remap(name))?, type_name(ty)?, qos))
    };
    let in_qos = input_qos(params.qos_input);
    let (n, t, q) = topic(
        &params.topic_camera_info,
        CameraInfo::TYPE_NAME,
        in_qos.clone(),
    )?;
    let info_topic = node
        .create_topic(&n, t, &q)
        .map_err(dds("camera info topic"))?;
    let (n, t, q) = topic(
        &params.topic_detections,
        Detection2DArray::TYPE_NAME,
        in_qos.clone(),
    )?;
    let det_topic = node
        .create_topic(&n, t, &q)
        .map_err(dds("detections topic"))?;
    let (n, t, q) = topic(
        &params.topic_output,
        RoiEncodingArray::TYPE_NAME,
        RELIABLE_10,
    )?;
    let out_topic = node.create_topic(&n, t, &q).map_err(dds("output topic"))?;
    let (n, t, q) = topic("/diagnostics", DiagnosticArray::TYPE_NAME, RELIABLE_10)?;
    let diag_topic = node
        .create_topic(&n, t, &q)
        .map_err(dds("diagnostics topic"))?;

    let info_sub: Subscription<CameraInfo> = node
        .create_subscription(&info_topic, Some(in_qos.clone()))
        .map_err(dds("camera info subscription"))?;
    let det_sub: Subscription<Detection2DArray> = node
        .create_subscription(&det_topic, Some(in_qos.clone()))
        .map_err(dds("detections subscription"))?;
    let img_sub: Option<Subscription<Image>> = if params.crops_enabled {
        let (n, t, q) = topic(&params.topic_image, Image::TYPE_NAME, in_qos.clone())?;
        let img_topic = node.create_topic(&n, t, &q).map_err(dds("image topic"))?;
        Some(
            node.create_subscription(&img_topic, Some(in_qos.clone()))
                .map_err(dds("image subscription"))?,
        )
    } else {
        None
    };
    let out_pub: Option<Publisher<RawCdr>> = if params.transport_ros2 {
        Some(
            node.create_publisher(&out_topic, Some(RELIABLE_10))
                .map_err(dds("output publisher"))?,
        )
    } else {
        None
    };
    let diag_pub: Publisher<DiagnosticArray> = node
        .create_publisher(&diag_topic, Some(RELIABLE_10))
        .map_err(dds("diagnostics publisher"))?;
    let shm = if params.transport_iceoryx2 {
        Some(ShmPublisher::new(&ShmSettings::from_params(&params))?)
    } else {
        None
    };

    let mut pipeline = Pipeline::new(&params);
    if let Some(path) = params.camera_info_url.strip_prefix("file://") {
        let info = load_calibration(std::path::Path::new(path))
            .map_err(|e| NodeError::Calibration(e.to_string()))?;
        pipeline.set_fallback_camera_info(info);
    }
    let node = &graph.node;
    rosout!(
        *node,
        RosLogLevel::Info,
        "{} started: {} -> {}{}",
        node.fully_qualified_name(),
        ros.remap(&params.topic_detections),
        ros.remap(&params.topic_output),
        if shm.is_some() { " and iceoryx2" } else { "" }
    );

    let start = Instant::now();
    let mut diag = DiagnosticsState::default();
    let mut last_detections: Option<Instant> = None;
    let mut last_report = Instant::now();
    let mut last_logged_problem: Option<String> = None;
    let mut tick = tokio::time::interval(Duration::from_secs(1));
    let mut sigterm = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .map_err(|e| NodeError::Runtime(format!("SIGTERM handler: {e}")))?;
    let ctrl_c = tokio::signal::ctrl_c();
    tokio::pin!(ctrl_c);
    let mut info_stream = std::pin::pin!(info_sub.async_stream());
    let mut det_stream = std::pin::pin!(det_sub.async_stream());
    let img_stream = match &img_sub {
        Some(s) => s.async_stream().left_stream(),
        None => futures::stream::pending().right_stream(),
    };
    let mut img_stream = std::pin::pin!(img_stream);

    let mut out = Outputs {
        shm,
        ros2: out_pub,
        cdr: Vec::new(),
        published: 0,
        start,
    };

    loop {
        tokio::select! {
            Some(r) = info_stream.next() => match r {
                Ok((m, _)) => pipeline.push_camera_info(m),
                Err(e) => pipeline.note_undecodable("camera info", false, format!("{e:?}")),
            },
            Some(r) = det_stream.next() => {
                last_detections = Some(Instant::now());
                match r {
                    Ok((m, _)) => pipeline.push_detections(m, start.elapsed().as_nanos() as u64),
                    Err(e) => pipeline.note_undecodable("detections", true, format!("{e:?}")),
                }
                out.emit(&mut pipeline, &mut diag)?;
            },
            Some(r) = img_stream.next() => {
                match r {
                    Ok((m, _)) => pipeline.push_image(m),
                    Err(e) => pipeline.note_undecodable("image", false, format!("{e:?}")),
                }
                out.emit(&mut pipeline, &mut diag)?;
            },
            _ = tick.tick() => {
                if let Ok(mut s) = slot.lock()
                    && let Some(next) = s.pending.take()
                {
                    pipeline.set_params(&next);
                    s.current = next;
                }
                diag.set_since_detections(last_detections.map(|t| t.elapsed()));
                let report = diag.report(
                    NODE_NAME,
                    Header { stamp: now_stamp(), frame_id: String::new() },
                    last_report.elapsed(),
                    &Snapshot {
                        counters: pipeline.counters(),
                        shm: out.shm.as_ref().map(|s| &s.counters),
                        ros2_published: out.published,
                        last_problem: pipeline.last_problem.as_deref(),
                    },
                );
                last_report = Instant::now();
                let _ = diag_pub.publish(report);
                if pipeline.last_problem != last_logged_problem {
                    if let Some(p) = &pipeline.last_problem {
                        rosout!(graph.node, RosLogLevel::Warn, "{p}");
                    }
                    last_logged_problem = pipeline.last_problem.clone();
                }
            },
            _ = &mut ctrl_c => break,
            _ = sigterm.recv() => break,
        }
    }
    // In-flight frames: whatever was received is assembled, encoded and sent.
    pipeline.finish();
    out.emit(&mut pipeline, &mut diag)?;
    rosout!(
        graph.node,
        RosLogLevel::Info,
        "shutting down after {} frames",
        pipeline.counters().frames_out
    );
    tokio::time::sleep(SHUTDOWN_LINGER).await;
    let c = pipeline.counters();
    eprintln!(
        "kpe_node: {} frames in, {} encoded, {} published",
        c.frames_in, c.frames_out, out.published
    );
    Ok(())
}
