//! `kpe_bench shm`: latency from an assembled frame to a subscriber holding its
//! sample, against raw iceoryx2 publish-receive of the same payload sizes, in one run.
//!
//! Publisher and subscriber share a thread, so the figures are the work of the path itself
//! (loan, encode, send, receive), without scheduler wake-ups, which on a shared 2-core
//! machine would swamp them.

use std::time::{Duration, Instant};

use anyhow::anyhow;
use iceoryx2::prelude::*;
use serde::Serialize;

use kpe_node::commands::bench::{bench_boxes, kitti_camera};
use kpe_node::config::{Mode, Parameters};
use kpe_node::io::iceoryx2::{ShmPublisher, ShmSettings, ShmSubscriber, create_node, open_service};
use kpe_node::msgs::builtin_interfaces::Time;
use kpe_node::msgs::vision_msgs::{Detection2D, Detection2DArray};
use kpe_node::pipeline::Pipeline;

/// p50 and p99 in microseconds.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Percentiles {
    pub p50_us: f64,
    pub p99_us: f64,
}

fn percentiles(mut v: Vec<Duration>) -> Percentiles {
    v.sort_unstable();
    let at = |q: f64| {
        let i = ((v.len() as f64 - 1.0) * q).round() as usize;
        v.get(i).map_or(f64::NAN, |d| d.as_secs_f64() * 1e6)
    };
    Percentiles {
        p50_us: at(0.5),
        p99_us: at(0.99),
    }
}

#[derive(Debug, Serialize)]
struct RawRow {
    payload_bytes: usize,
    publish_receive: Percentiles,
}

#[derive(Debug, Serialize)]
struct CaseRow {
    case: &'static str,
    payload_bytes: usize,
    /// Assembled frame to the subscriber holding the sample.
    total: Percentiles,
    /// The same frames encoded into the pipeline's own memory, no transport.
    encode_only: Percentiles,
    /// Raw iceoryx2 at this payload size, same run.
    raw_iceoryx2: Percentiles,
    /// From the encoded sample (before send) to the subscriber holding it.
    send_receive: Percentiles,
}

#[derive(Debug, Serialize)]
struct ShmReport {
    raw: Vec<RawRow>,
    cases: Vec<CaseRow>,
}

fn service_name(tag: &str) -> String {
    format!("kpe_bench/{tag}/{}", std::process::id())
}

/// Raw iceoryx2: loan `len` bytes, send, receive, release; same service settings as ours.
fn raw_round_trip(len: usize, iters: usize) -> anyhow::Result<Percentiles> {
    let settings = ShmSettings {
        service: service_name(&format!("raw{len}")),
        max_subscribers: 2,
        buffer_size: 2,
    };
    // The same node and service settings as ours; only the publish path is raw.
    let node = create_node("kpe_bench_raw")?;
    let service = open_service(&node, &settings)?;
    let publisher = service
        .publisher_builder()
        .initial_max_slice_len(len)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .map_err(|e| anyhow!("publisher: {e:?}"))?;
    let subscriber = service
        .subscriber_builder()
        .create()
        .map_err(|e| anyhow!("subscriber: {e:?}"))?;
    let mut times = Vec::with_capacity(iters);
    for i in 0..iters + 5 {
        let t0 = Instant::now();
        let mut sample = publisher
            .loan_slice_uninit(len)
            .map_err(|e| anyhow!("loan: {e:?}"))?;
        sample.user_header_mut().sequence = i as u64;
        // SAFETY: as in ShmPublisher: shared memory always holds bytes. Nothing is written,
        // which is the point of the baseline: the cost of moving a sample, not filling it.
        let sample = unsafe { sample.assume_init() };
        sample.send().map_err(|e| anyhow!("send: {e:?}"))?;
        let got = subscriber
            .receive()
            .map_err(|e| anyhow!("receive: {e:?}"))?
            .ok_or_else(|| anyhow!("raw sample not received"))?;
        std::hint::black_box(got.payload().len());
        let dt = t0.elapsed();
        drop(got);
        if i >= 5 {
            times.push(dt);
        }
    }
    Ok(percentiles(times))
}

fn detections(n: usize, frame: u32) -> Detection2DArray {
    let mut d = Detection2DArray::default();
    d.header.stamp = Time {
        sec: 1_000 + (frame / 30) as i32,
        nanosec: (frame % 30) * 33_333_333,
    };
    for b in bench_boxes(n, 1242.0, 375.0) {
        let mut det = Detection2D::default();
        det.bbox.center.position.x = (b.x_min + b.x_max) / 2.0;
        det.bbox.center.position.y = (b.y_min + b.y_max) / 2.0;
        det.bbox.size_x = b.x_max - b.x_min;
        det.bbox.size_y = b.y_max - b.y_min;
        d.detections.push(det);
    }
    d
}

/// One case's figures.
struct CaseTimes {
    total: Percentiles,
    encode_only: Percentiles,
    send_receive: Percentiles,
    payload: usize,
}

fn case(params: &Parameters, boxes: usize, iters: usize) -> anyhow::Result<CaseTimes> {
    let settings = ShmSettings {
        service: service_name(&format!("case{boxes}")),
        max_subscribers: 2,
        buffer_size: 2,
    };
    let mut p = params.clone();
    p.iceoryx2_service = settings.service.clone();
    let mut publisher = ShmPublisher::new(&settings)?;
    let subscriber = ShmSubscriber::new(&settings, "kpe_bench_subscriber")?;
    let mut pipeline = Pipeline::new(&p.pipeline_config());
    pipeline.push_camera_info(kitti_camera(true));
    let mut total = Vec::with_capacity(iters);
    let mut encode_only = Vec::with_capacity(iters);
    let mut send_receive = Vec::with_capacity(iters);
    let mut payload = 0;
    for i in 0..2 * (iters + 5) {
        let frame = i as u32;
        pipeline.push_detections(detections(boxes, frame), u64::from(frame));
        // The frame is assembled once it is pushed; the clock starts here.
        let t0 = Instant::now();
        if pipeline.prepare_next().is_none() {
            return Err(anyhow!("the benchmark frame was not assembled"));
        }
        if i % 2 == 0 {
            let mut encoded = t0;
            publisher.publish_prepared(&mut pipeline, |_, _| encoded = Instant::now())?;
            let got = subscriber
                .receive()?
                .ok_or_else(|| anyhow!("frame not received"))?;
            let (dt, sr) = (t0.elapsed(), encoded.elapsed());
            payload = got.payload().len();
            drop(got);
            if i >= 10 {
                total.push(dt);
                send_receive.push(sr);
            }
        } else {
            pipeline.encode_prepared_owned()?;
            let dt = t0.elapsed();
            if i >= 10 {
                encode_only.push(dt);
            }
        }
    }
    Ok(CaseTimes {
        total: percentiles(total),
        encode_only: percentiles(encode_only),
        send_receive: percentiles(send_receive),
        payload,
    })
}

pub fn run(json: bool) -> anyhow::Result<()> {
    set_log_level_from_env_or(LogLevel::Error);
    let mut raw = Vec::new();
    for (len, iters) in [
        (4 << 10, 2000),
        (64 << 10, 2000),
        (1 << 20, 1000),
        (16 << 20, 200),
        (64 << 20, 100),
    ] {
        raw.push(RawRow {
            payload_bytes: len,
            publish_receive: raw_round_trip(len, iters)?,
        });
    }
    let sparse = Parameters {
        mode: Mode::Sparse,
        ..Parameters::default()
    };
    let mut dense = Parameters {
        mode: Mode::Both,
        ..Parameters::default()
    };
    dense.encoding.dense.height = 32;
    dense.encoding.dense.width = 32;
    let mut cases = Vec::new();
    for (name, params, boxes, iters) in [
        ("20 boxes sparse", &sparse, 20, 2000),
        ("64 boxes sparse + 32x32 dense", &dense, 64, 200),
    ] {
        let t = case(params, boxes, iters)?;
        cases.push(CaseRow {
            case: name,
            payload_bytes: t.payload,
            total: t.total,
            encode_only: t.encode_only,
            send_receive: t.send_receive,
            raw_iceoryx2: raw_round_trip(t.payload, iters)?,
        });
    }
    let report = ShmReport { raw, cases };
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(anyhow::Error::from)?
        );
        return Ok(());
    }
    println!("raw iceoryx2 publish -> receive (same thread), by payload size:");
    for r in &report.raw {
        println!(
            "  {:>10} bytes  p50 {:>7.2} us  p99 {:>7.2} us",
            r.payload_bytes, r.publish_receive.p50_us, r.publish_receive.p99_us
        );
    }
    println!("kpe_node: assembled frame -> subscriber holds the sample:");
    for c in &report.cases {
        println!(
            "  {:<30} {:>9} bytes\n    total p50 {:>8.2} us p99 {:>8.2} us | in-process encode p50 {:>8.2} us | send->receive p50 {:>5.2} us p99 {:>5.2} us | raw iceoryx2 p50 {:>5.2} us p99 {:>5.2} us",
            c.case,
            c.payload_bytes,
            c.total.p50_us,
            c.total.p99_us,
            c.encode_only.p50_us,
            c.send_receive.p50_us,
            c.send_receive.p99_us,
            c.raw_iceoryx2.p50_us,
            c.raw_iceoryx2.p99_us
        );
    }
    Ok(())
}
