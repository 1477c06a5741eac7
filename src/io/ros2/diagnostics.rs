//! `/diagnostics` in diagnostic_updater's style: one status per task, named
//! `kpe_encoder: <task>`, with rates, latency and drop counts as key-values. The clock is
//! the caller's, so this file is plain arithmetic.

use std::time::Duration;

use crate::io::sink::SinkReport;
use crate::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use crate::msgs::std_msgs::Header;
use crate::pipeline::{Counters, Problem};

/// Inputs silent for this long make the input status WARN (ERROR after 4x).
pub const STALE_AFTER: Duration = Duration::from_secs(3);

/// The node's totals at a report.
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a> {
    pub counters: &'a Counters,
    /// Each output's name and report (`Outputs::reports`).
    pub outputs: &'a [(&'static str, SinkReport)],
    /// Input messages their publishers sent that never arrived.
    pub inputs_lost: u64,
    pub last_problem: Option<&'a Problem>,
    /// Which clock stamps the report (`use_sim_time`), as the inputs status shows it.
    pub clock: &'a str,
    /// A managed node's lifecycle (`None` without `--lifecycle`).
    pub lifecycle: Option<Managed>,
    /// Whether inputs are processed (false: a managed node that is inactive).
    pub active: bool,
    /// Parameter sets the services accepted that the loop has applied (a peer that changed a
    /// parameter waits for this count rather than for a guessed time).
    pub parameter_sets_applied: u64,
    /// DDS Security: `off`, or `on (enforce, enclave /kpe_encoder)` and the like.
    pub security: &'a str,
}

/// A managed node's state and what its lifecycle dropped.
#[derive(Debug, Clone, Copy)]
pub struct Managed {
    pub state: &'static str,
    pub dropped_inactive: u64,
    pub unreadable_requests: u64,
}

/// What the node saw since the last report, and the totals.
#[derive(Debug, Default)]
pub struct DiagnosticsState {
    last: Counters,
    latencies_us: Vec<f64>,
    since_detections: Option<Duration>,
}

fn kv(key: &str, value: impl ToString) -> KeyValue {
    KeyValue {
        key: key.into(),
        value: value.to_string(),
    }
}

fn status(
    level: u8,
    task: &str,
    node: &str,
    message: String,
    values: Vec<KeyValue>,
) -> DiagnosticStatus {
    DiagnosticStatus {
        level,
        name: format!("{node}: {task}"),
        message,
        hardware_id: String::new(),
        values,
    }
}

impl DiagnosticsState {
    /// One frame's latency, from its detections arriving to its outputs being sent.
    pub fn record_latency(&mut self, d: Duration) {
        if self.latencies_us.len() < 100_000 {
            self.latencies_us.push(d.as_secs_f64() * 1e6);
        }
    }

    /// Time since the last detections arrived (`None`: never).
    pub fn set_since_detections(&mut self, d: Option<Duration>) {
        self.since_detections = d;
    }

    /// The report for the `period` just ended.
    pub fn report(
        &mut self,
        node: &str,
        header: Header,
        period: Duration,
        now: &Snapshot<'_>,
    ) -> DiagnosticArray {
        let p = Period {
            now: now.counters,
            last: &self.last,
            secs: period.as_secs_f64().max(1e-3),
        };
        let mut inputs = self.input_status(node, &p);
        inputs
            .values
            .push(kv("input messages lost in transit", now.inputs_lost));
        inputs.values.push(kv("clock", now.clock));
        inputs
            .values
            .push(kv("parameter sets applied", now.parameter_sets_applied));
        match now.lifecycle {
            None => inputs.values.push(kv("lifecycle", "unmanaged")),
            Some(m) => inputs.values.extend([
                kv("lifecycle", m.state),
                kv("inputs dropped while inactive", m.dropped_inactive),
                kv("unreadable lifecycle requests", m.unreadable_requests),
            ]),
        }
        if !now.active {
            inputs.level = DiagnosticStatus::OK;
            inputs.message = "inactive: inputs are dropped until activate".to_string();
        }
        self.latencies_us.sort_by(f64::total_cmp);
        let encoding = encoding_status(node, &p, &self.latencies_us, now.last_problem);
        let outputs = output_status(node, now);
        self.last = now.counters.clone();
        self.latencies_us.clear();
        DiagnosticArray {
            header,
            status: vec![inputs, encoding, outputs],
        }
    }

    /// Whether detections arrive, and the input rates.
    fn input_status(&self, node: &str, p: &Period<'_>) -> DiagnosticStatus {
        let (c, l) = (p.now, p.last);
        let (level, message) = match self.since_detections {
            None => (
                DiagnosticStatus::WARN,
                "no detections received yet".to_string(),
            ),
            Some(d) if d > 4 * STALE_AFTER => (
                DiagnosticStatus::ERROR,
                format!("no detections for {:.1} s", d.as_secs_f64()),
            ),
            Some(d) if d > STALE_AFTER => (
                DiagnosticStatus::WARN,
                format!("no detections for {:.1} s", d.as_secs_f64()),
            ),
            Some(_) => (DiagnosticStatus::OK, "receiving".to_string()),
        };
        let values = vec![
            kv("detections rate (Hz)", p.rate(c.frames_in, l.frames_in)),
            kv(
                "camera_info rate (Hz)",
                p.rate(c.camera_infos_in, l.camera_infos_in),
            ),
            kv("image rate (Hz)", p.rate(c.images_in, l.images_in)),
            kv("detections received", c.frames_in),
            kv("camera_infos received", c.camera_infos_in),
            kv("images received", c.images_in),
            kv(
                "undecodable inputs",
                c.inputs_bad_payload + c.skipped_bad_payload,
            ),
        ];
        status(level, "inputs", node, message, values)
    }
}

/// A managed node's report while unconfigured: no inputs or outputs are open yet.
pub fn unconfigured(node: &str, header: Header, clock: &str) -> DiagnosticArray {
    let values = vec![kv("lifecycle", "unconfigured"), kv("clock", clock)];
    let message = "unconfigured: no inputs or outputs open".to_string();
    DiagnosticArray {
        header,
        status: vec![status(
            DiagnosticStatus::OK,
            "lifecycle",
            node,
            message,
            values,
        )],
    }
}

/// The counters at both ends of a report's period.
struct Period<'a> {
    now: &'a Counters,
    last: &'a Counters,
    secs: f64,
}

impl Period<'_> {
    fn rate(&self, now: u64, before: u64) -> String {
        format!("{:.2}", now.saturating_sub(before) as f64 / self.secs)
    }
}

/// The `q` quantile of sorted latencies, or "n/a".
fn quantile(sorted: &[f64], q: f64) -> String {
    let i = ((sorted.len().saturating_sub(1)) as f64 * q).round() as usize;
    sorted
        .get(i)
        .map_or_else(|| "n/a".to_string(), |v| format!("{v:.1}"))
}

/// Whether frames are encoded, why not, and the latency.
fn encoding_status(
    node: &str,
    p: &Period<'_>,
    sorted_latencies_us: &[f64],
    last_problem: Option<&Problem>,
) -> DiagnosticStatus {
    let (c, l) = (p.now, p.last);
    let bad_cal = c
        .skipped_bad_calibration
        .saturating_sub(l.skipped_bad_calibration);
    let no_info = c
        .skipped_no_camera_info
        .saturating_sub(l.skipped_no_camera_info);
    let (level, message) = if bad_cal > 0 {
        let why = last_problem.map(ToString::to_string).unwrap_or_default();
        (
            DiagnosticStatus::ERROR,
            format!("{bad_cal} frames skipped for a bad calibration: {why}"),
        )
    } else if no_info > 0 {
        (
            DiagnosticStatus::WARN,
            format!("{no_info} frames skipped: no camera info"),
        )
    } else if c.queue_drops > l.queue_drops {
        (
            DiagnosticStatus::WARN,
            "queues overflowed: oldest inputs dropped".to_string(),
        )
    } else {
        (DiagnosticStatus::OK, "ok".to_string())
    };
    let values = vec![
        kv(
            "frames encoded rate (Hz)",
            p.rate(c.frames_out, l.frames_out),
        ),
        kv("frames encoded", c.frames_out),
        kv("rois encoded", c.rois_encoded),
        kv("latency p50 (us)", quantile(sorted_latencies_us, 0.5)),
        kv("latency max (us)", quantile(sorted_latencies_us, 1.0)),
        kv("skipped: no camera info", c.skipped_no_camera_info),
        kv("skipped: bad calibration", c.skipped_bad_calibration),
        kv("skipped: undecodable detections", c.skipped_bad_payload),
        kv("skipped: out of order", c.out_of_order),
        kv("queue drops", c.queue_drops),
        kv("boxes dropped: non-finite", c.boxes_invalid_nonfinite),
        kv("boxes dropped: empty", c.boxes_invalid_empty),
        kv("boxes dropped: over limits", c.boxes_over_limit),
        kv("frames without crops: no image", c.crops_no_image),
        kv("frames without crops: not croppable", c.crops_failed),
        kv("compressed images undecodable", c.images_undecodable),
    ];
    status(level, "encoding", node, message, values)
}

/// What reached each output: each sink's counters as it labels them, WARN when one says
/// frames did not reach it.
fn output_status(node: &str, now: &Snapshot<'_>) -> DiagnosticStatus {
    let mut values = vec![
        kv("security", now.security),
        kv(
            "DDS fragmented samples refused",
            super::patched_dds::refused_fragmented_samples(),
        ),
    ];
    let mut level = DiagnosticStatus::OK;
    let mut message = "ok".to_string();
    for (_, report) in now.outputs {
        values.extend(report.counters.iter().map(|c| kv(c.label, c.value)));
        if let Some(warning) = report.warning {
            level = DiagnosticStatus::WARN;
            message = warning.to_string();
        }
    }
    status(level, "outputs", node, message, values)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap<'a>(c: &'a Counters, problem: Option<&'a Problem>) -> Snapshot<'a> {
        Snapshot {
            counters: c,
            outputs: &[],
            inputs_lost: 0,
            last_problem: problem,
            clock: "wall",
            lifecycle: None,
            active: true,
            parameter_sets_applied: 0,
            security: "off",
        }
    }

    #[test]
    fn levels_follow_inputs_and_calibrations() {
        let mut d = DiagnosticsState::default();
        let c = Counters::default();
        let r = d.report(
            "kpe_encoder",
            Header::default(),
            Duration::from_secs(1),
            &snap(&c, None),
        );
        assert_eq!(r.status[0].name, "kpe_encoder: inputs");
        assert_eq!(r.status[0].level, DiagnosticStatus::WARN);
        d.set_since_detections(Some(Duration::from_millis(10)));
        let c = Counters {
            frames_in: 30,
            frames_out: 28,
            skipped_bad_calibration: 2,
            ..Counters::default()
        };
        d.record_latency(Duration::from_micros(40));
        let r = d.report(
            "kpe_encoder",
            Header::default(),
            Duration::from_secs(1),
            &snap(&c, Some(&Problem::Internal("K is zero".into()))),
        );
        assert_eq!(r.status[0].level, DiagnosticStatus::OK);
        assert_eq!(r.status[1].level, DiagnosticStatus::ERROR);
        assert!(r.status[1].message.contains("K is zero"));
        let get = |s: &DiagnosticStatus, k: &str| {
            s.values
                .iter()
                .find(|v| v.key == k)
                .map(|v| v.value.clone())
        };
        assert_eq!(
            get(&r.status[0], "detections rate (Hz)").as_deref(),
            Some("30.00")
        );
        assert_eq!(
            get(&r.status[1], "latency p50 (us)").as_deref(),
            Some("40.0")
        );
        // Next period: nothing new is bad, but detections stopped.
        d.set_since_detections(Some(Duration::from_secs(20)));
        let r = d.report(
            "kpe_encoder",
            Header::default(),
            Duration::from_secs(1),
            &snap(&c, None),
        );
        assert_eq!(r.status[0].level, DiagnosticStatus::ERROR);
        assert_eq!(r.status[1].level, DiagnosticStatus::OK);
    }
    #[test]
    fn an_inactive_node_says_so_instead_of_warning() {
        let mut d = DiagnosticsState::default();
        let c = Counters::default();
        let mut s = snap(&c, None);
        s.active = false;
        s.lifecycle = Some(Managed {
            state: "inactive",
            dropped_inactive: 7,
            unreadable_requests: 0,
        });
        let r = d.report("kpe_encoder", Header::default(), Duration::from_secs(1), &s);
        let inputs = &r.status[0];
        assert_eq!(inputs.level, DiagnosticStatus::OK);
        assert!(inputs.message.starts_with("inactive"), "{}", inputs.message);
        let get = |k: &str| {
            inputs
                .values
                .iter()
                .find(|v| v.key == k)
                .map(|v| v.value.clone())
        };
        assert_eq!(get("lifecycle").as_deref(), Some("inactive"));
        assert_eq!(get("inputs dropped while inactive").as_deref(), Some("7"));
        let u = unconfigured("kpe_encoder", Header::default(), "wall");
        assert_eq!(u.status.len(), 1);
        assert_eq!(u.status[0].name, "kpe_encoder: lifecycle");
        assert_eq!(u.status[0].values[0].value, "unconfigured");
    }
}
