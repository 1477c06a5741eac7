//! Steady-state frame processing allocates nothing: once warm, reading the detections' CDR,
//! `Pipeline::next_frame` and `EncodedFrame::write_cdr` run without a single heap allocation
//! (camera infos and images are decoded first),
//! on every path a frame takes: sparse, dense (split over two cores for big frames), crops from
//! raw and JPEG images, tensors, and the Foxglove annotations. Allocations are counted in
//! the whole process, the helper thread of big frames included; the paths run one after
//! another in one test, so nothing else in the process allocates meanwhile.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use kpe_node::config::Parameters;
use kpe_node::pipeline::{Input, Pipeline};

/// Counts allocations of every thread while armed.
struct Counting;

static ARMED: AtomicBool = AtomicBool::new(false);
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

fn note() {
    if ARMED.load(Ordering::Relaxed) {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
    }
}

/// Runs `f` armed and returns the allocations made meanwhile in the whole process.
fn armed<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let before = ALLOCS.load(Ordering::SeqCst);
    ARMED.store(true, Ordering::SeqCst);
    let out = f();
    ARMED.store(false, Ordering::SeqCst);
    (out, ALLOCS.load(Ordering::SeqCst) - before)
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
fn warm_frames_allocate_nothing_on_any_path() {
    // The last dense case's output (3 ROIs of 64 x 64 x 16 floats, 768 KiB) is split over
    // two cores: the hand-over to the helper, and the helper, must not allocate either.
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
        warm_frames(&format!("mode {mode}, grid {grid:?}"), &p, Image::None);
    }
    for format in ["image", "tensor"] {
        let mut p = Parameters::default();
        p.set_from_str("crops.enabled", "true").expect("crops");
        p.set_from_str("crops.format", format).expect("format");
        warm_frames(&format!("crops from raw images, {format}"), &p, Image::Raw);
    }
    let mut p = Parameters::default();
    p.set_from_str("crops.enabled", "true").expect("crops");
    p.set_from_str("image_transport", "compressed")
        .expect("transport");
    warm_frames("crops from JPEG images", &p, Image::Jpeg);
}

/// Which image each frame carries.
#[derive(Clone, Copy, PartialEq)]
enum Image {
    None,
    Raw,
    Jpeg,
}

/// Twelve frames through a pipeline of `p`; from the third on, the detections' push,
/// `next_frame`, `write_cdr` and the annotations run armed and may not allocate.
fn warm_frames(what: &str, p: &Parameters, image: Image) {
    use kpe_node::msgs::foxglove_msgs::ImageAnnotations;
    use kpe_node::msgs::sensor_msgs::CompressedImage;
    use kpe_node::pipeline::compressed::Codec;
    let mut pipe = Pipeline::new(&p.pipeline_config());
    let (format, jpeg) = compressed_picture(Codec::Jpeg);
    let mut info = common::camera_info();
    info.roi = Default::default();
    let (mut buf, mut notes) = (Vec::new(), ImageAnnotations::default());
    let mut total = 0;
    for i in 0..12 {
        let mut det = common::detections();
        det.header.stamp.sec += i;
        let mut inf = info.clone();
        inf.header.stamp = det.header.stamp;
        let header = inf.header.clone();
        pipe.push_camera_info(inf);
        match image {
            Image::None => {}
            Image::Raw => {
                let mut img = raw_picture();
                img.header = header;
                pipe.push_image(img);
            }
            Image::Jpeg => pipe.push_compressed_image(CompressedImage {
                header,
                format: format.clone(),
                data: jpeg.clone(),
            }),
        }
        // The detections arrive as CDR, read into buffers an earlier frame left; any image
        // is decoded inside `next_frame`.
        let det = kpe_node::msgs::encode(&det).expect("encode");
        let (crops, n) = armed(|| {
            pipe.push(Input::Detections, &det, i as u64);
            let frame = pipe.next_frame().expect("frame");
            frame.write_cdr(&mut buf);
            kpe_node::pipeline::annotations_into(frame, &frame.blocks(), &mut notes);
            frame.crop_format.is_some()
        });
        assert_eq!(crops, image != Image::None, "{what}: frame {i} crops");
        if i >= 2 {
            total += n;
        }
    }
    assert_eq!(total, 0, "{what}: allocations in warm frames");
    assert_eq!(pipe.counters().frames_out, 12, "{what}");
    assert_eq!(pipe.counters().images_undecodable, 0, "{what}");
    assert!(buf.len() > 100 && !notes.points.is_empty(), "{what}");
}

/// A 1242 x 375 rgb8 picture of the test camera's size.
fn raw_picture() -> kpe_node::msgs::sensor_msgs::Image {
    let info = common::camera_info();
    let (w, h) = (info.width as usize, info.height as usize);
    kpe_node::msgs::sensor_msgs::Image {
        height: h as u32,
        width: w as u32,
        encoding: "rgb8".into(),
        step: (w * 3) as u32,
        data: (0..w * h * 3).map(|i| ((i * 7) % 251) as u8).collect(),
        ..Default::default()
    }
}

/// A 1242 x 375 rgb8 picture of the test camera's size, as JPEG or PNG.
fn compressed_picture(codec: kpe_node::pipeline::compressed::Codec) -> (String, Vec<u8>) {
    let c = kpe_node::synth_compress::compress(&raw_picture(), codec).expect("compress");
    (c.format, c.data)
}
