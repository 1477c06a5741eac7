//! Steady-state frame processing allocates nothing: once warm, `Pipeline::next_frame` and
//! `EncodedFrame::write_cdr` run without a single heap allocation (inputs are decoded first).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use kpe_node::config::Parameters;
use kpe_node::pipeline::Pipeline;

/// Counts allocations of the current thread while armed (other threads of the test harness
/// may allocate meanwhile).
struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    if ARMED.try_with(Cell::get).unwrap_or(false) {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(p, l, new) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

#[test]
fn warm_pipeline_allocates_nothing_per_frame() {
    // The last case's dense output (3 ROIs of 64 x 64 x 16 floats, 768 KiB) is split over
    // two cores: the hand-over to the helper must not allocate either.
    for (mode, grid) in [
        ("sparse", None),
        ("dense", None),
        ("both", None),
        ("dense", Some("64")),
    ] {
        let mut p = Parameters::default();
        p.set_from_str("mode", mode).expect("mode");
        if let Some(g) = grid {
            p.set_from_str("dense.height", g).expect("height");
            p.set_from_str("dense.width", g).expect("width");
        }
        let mut pipe = Pipeline::new(&p.pipeline_config());
        let mut info = common::camera_info();
        info.roi = Default::default();
        let mut buf = Vec::new();
        for i in 0..20 {
            let mut det = common::detections();
            det.header.stamp.sec += i;
            let mut inf = info.clone();
            inf.header.stamp = det.header.stamp;
            pipe.push_camera_info(inf);
            pipe.push_detections(det, i as u64);
            // Frames after the first two run armed: no allocation may happen inside.
            ARMED.with(|a| a.set(i >= 2));
            let frame = pipe.next_frame().expect("frame");
            frame.write_cdr(&mut buf);
            ARMED.with(|a| a.set(false));
            assert!(buf.len() > 100);
        }
        assert_eq!(
            ALLOCS.with(Cell::get),
            0,
            "mode {mode}: allocations in warm frames"
        );
        assert_eq!(pipe.counters().frames_out, 20);
    }
}

/// A 1242 x 375 rgb8 picture of the test camera's size, as JPEG or PNG.
fn compressed_picture(codec: kpe_node::pipeline::compressed::Codec) -> (String, Vec<u8>) {
    let info = common::camera_info();
    let (w, h) = (info.width as usize, info.height as usize);
    let data = (0..w * h * 3).map(|i| ((i * 7) % 251) as u8).collect();
    let image = kpe_node::msgs::sensor_msgs::Image {
        height: h as u32,
        width: w as u32,
        encoding: "rgb8".into(),
        step: (w * 3) as u32,
        data,
        ..Default::default()
    };
    let c = kpe_node::synth_compress::compress(&image, codec).expect("compress");
    (c.format, c.data)
}

#[test]
fn warm_jpeg_frames_decode_without_allocating() {
    use kpe_node::msgs::sensor_msgs::CompressedImage;
    use kpe_node::pipeline::compressed::Codec;
    let mut p = Parameters::default();
    p.set_from_str("crops.enabled", "true").expect("crops");
    p.set_from_str("image_transport", "compressed")
        .expect("transport");
    let mut pipe = Pipeline::new(&p.pipeline_config());
    let (format, jpeg) = compressed_picture(Codec::Jpeg);
    let mut info = common::camera_info();
    info.roi = Default::default();
    let mut buf = Vec::new();
    for i in 0..12 {
        let mut det = common::detections();
        det.header.stamp.sec += i;
        let mut inf = info.clone();
        inf.header.stamp = det.header.stamp;
        let header = inf.header.clone();
        let image = CompressedImage {
            header,
            format: format.clone(),
            data: jpeg.clone(),
        };
        pipe.push_camera_info(inf);
        pipe.push_compressed_image(image);
        pipe.push_detections(det, i as u64);
        // The image is decoded inside `next_frame`: warm frames may not allocate there.
        ARMED.with(|a| a.set(i >= 2));
        let frame = pipe.next_frame().expect("frame");
        assert!(frame.crop_format.is_some(), "frame {i} has crops");
        frame.write_cdr(&mut buf);
        ARMED.with(|a| a.set(false));
    }
    assert_eq!(ALLOCS.with(Cell::get), 0, "allocations in warm JPEG frames");
    assert_eq!(pipe.counters().images_undecodable, 0);
}
