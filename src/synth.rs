//! Synthetic logs: realistic cameras and moving boxes, for demos, tests and benchmarks.
//!
//! A generator, not a writer: it yields `(topic, log time, CDR bytes)` in log-time order and
//! the caller writes them wherever it likes. Seeded, so the same arguments give the same log.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::geometry::published_size;
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::sensor_msgs::{CameraInfo, CompressedImage, Image, RegionOfInterest};
use crate::msgs::std_msgs::Header;
use crate::msgs::vision_msgs::{
    BoundingBox2D, Detection2D, Detection2DArray, ObjectHypothesis, ObjectHypothesisWithPose,
    Point2D, Pose2D,
};
use crate::msgs::{self, CdrError, RosMessage};
use crate::pipeline::compressed::Codec;
use crate::synth_compress::compress;

/// The built-in cameras.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SynthCamera {
    /// KITTI colour camera (rectified), 1242 x 375.
    Kitti,
    /// nuScenes front camera, 1600 x 900.
    Nuscenes,
    /// NYU Depth v2 Kinect RGB camera with its plumb_bob distortion, 640 x 480.
    Nyu,
    /// A wide equidistant fisheye, 1280 x 1024 (over 180 degrees across the diagonal), its
    /// whole image inside the lens model's fold.
    Fisheye,
    /// The same sensor with a lens model whose fold lies inside the image, to show SPEC
    /// section 2's rule (points past it are encoded at the fold's edge and counted).
    FisheyeFold,
    /// plumb_bob, binning 2 and a region of interest: 500 x 300 published from 1280 x 720.
    Binned,
}

impl SynthCamera {
    pub fn camera_info(self) -> CameraInfo {
        let pinhole =
            |w: u32, h: u32, fx: f64, fy: f64, cx: f64, cy: f64, model: &str, d: Vec<f64>| {
                CameraInfo {
                    width: w,
                    height: h,
                    distortion_model: model.into(),
                    d,
                    k: [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
                    p: [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
                    ..CameraInfo::default()
                }
            };
        // The same 1280 x 1024 sensor under two equidistant lens models.
        let fisheye = |d| pinhole(1280, 1024, 330.0, 331.0, 642.0, 510.0, "equidistant", d);
        match self {
            SynthCamera::Kitti => pinhole(
                1242,
                375,
                721.5377,
                721.5377,
                609.5593,
                172.854,
                "plumb_bob",
                vec![0.0; 5],
            ),
            SynthCamera::Nuscenes => pinhole(
                1600,
                900,
                1266.42,
                1266.42,
                816.27,
                491.51,
                "plumb_bob",
                vec![0.0; 5],
            ),
            SynthCamera::Nyu => pinhole(
                640,
                480,
                518.857,
                519.470,
                325.582,
                253.736,
                "plumb_bob",
                vec![0.2079662, -0.5861383, 0.0007223, 0.0010480, 0.4985699],
            ),
            // theta_d rises to 2.92 before its fold at theta 2.98; the corners need 2.49.
            SynthCamera::Fisheye => fisheye(vec![0.02, -0.003, 0.0005, -0.00005]),
            // theta_d peaks at 2.42 (theta 2.38): the corners, at 2.49, lie past the fold.
            SynthCamera::FisheyeFold => fisheye(vec![0.05, -0.01, 0.002, -0.0003]),
            SynthCamera::Binned => {
                let mut i = pinhole(
                    1280,
                    720,
                    900.0,
                    900.0,
                    640.0,
                    360.0,
                    "plumb_bob",
                    vec![-0.28, 0.07, 0.0002, 2e-5, 0.0],
                );
                i.binning_x = 2;
                i.binning_y = 2;
                i.roi = RegionOfInterest {
                    x_offset: 100,
                    y_offset: 60,
                    height: 600,
                    width: 1000,
                    do_rectify: false,
                };
                i
            }
        }
    }

    pub fn frame_id(self) -> &'static str {
        "camera_optical_frame"
    }
}

/// What to synthesise.
#[derive(Debug, Clone)]
pub struct SynthOptions {
    pub camera: SynthCamera,
    pub frames: u32,
    pub boxes: u32,
    pub seed: u64,
    pub images: bool,
    /// Images as `sensor_msgs/CompressedImage` on `<topic_image>/compressed`.
    pub compressed: Option<Codec>,
    pub topic_camera_info: String,
    pub topic_detections: String,
    pub topic_image: String,
}

impl Default for SynthOptions {
    fn default() -> Self {
        Self {
            camera: SynthCamera::Kitti,
            frames: 100,
            boxes: 12,
            seed: 1,
            images: false,
            compressed: None,
            topic_camera_info: "/camera/camera_info".into(),
            topic_detections: "/detections".into(),
            topic_image: "/camera/image_raw".into(),
        }
    }
}

/// Why a frame could not be made.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    #[error(transparent)]
    Cdr(#[from] CdrError),
    #[error("compressing an image: {0}")]
    Compress(String),
}

/// One message of the log.
#[derive(Debug, Clone)]
pub struct SynthMessage {
    pub topic: String,
    pub type_name: &'static str,
    pub log_time: u64,
    pub data: Vec<u8>,
}

#[derive(Debug, Clone)]
struct Track {
    id: u32,
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
    w: f64,
    h: f64,
    theta: f64,
}

/// First frame's stamp, and the frame period (10 Hz).
const START_NS: u64 = 1_700_000_000_000_000_000;
const PERIOD_NS: u64 = 100_000_000;
/// Detector latency: detections are logged this long after their image.
const DETECTION_DELAY_NS: u64 = 30_000_000;

/// Generates the log frame by frame.
pub struct SynthLog {
    o: SynthOptions,
    info: CameraInfo,
    rng: ChaCha8Rng,
    tracks: Vec<Track>,
    next_id: u32,
    frame: u32,
    width: f64,
    height: f64,
}

impl SynthLog {
    pub fn new(o: SynthOptions) -> Self {
        let info = o.camera.camera_info();
        let (w, h) = published_size(&info);
        let (w, h) = (f64::from(w), f64::from(h));
        let mut s = Self {
            rng: ChaCha8Rng::seed_from_u64(o.seed),
            info,
            tracks: Vec::new(),
            next_id: 1,
            frame: 0,
            width: w,
            height: h,
            o,
        };
        for _ in 0..s.o.boxes {
            let t = s.spawn(true);
            s.tracks.push(t);
        }
        s
    }

    fn spawn(&mut self, anywhere: bool) -> Track {
        let (w, h) = (self.width, self.height);
        let r = &mut self.rng;
        let bw = r.random_range(0.04..0.25) * w;
        let bh = bw * r.random_range(0.6..1.6);
        let speed = 0.004 * w;
        let (mut vx, mut vy) = (
            r.random_range(-speed..speed),
            r.random_range(-speed..speed) * 0.5,
        );
        let (x, y) = if anywhere {
            (r.random_range(0.0..w), r.random_range(0.0..h))
        } else if r.random_bool(0.5) {
            // Enter across the left or the right edge, moving inwards.
            let left = r.random_bool(0.5);
            vx = if left { vx.abs() } else { -vx.abs() };
            (
                if left {
                    1.0 - bw / 2.5
                } else {
                    w - 2.0 + bw / 2.5
                },
                r.random_range(0.0..h),
            )
        } else {
            let top = r.random_bool(0.5);
            vy = if top { vy.abs() } else { -vy.abs() };
            (
                r.random_range(0.0..w),
                if top {
                    1.0 - bh / 2.5
                } else {
                    h - 2.0 + bh / 2.5
                },
            )
        };
        // About one box in ten is rotated (an oriented detector's output).
        let theta = if r.random_bool(0.1) {
            r.random_range(-0.6..0.6)
        } else {
            0.0
        };
        let id = self.next_id;
        self.next_id += 1;
        Track {
            id,
            x,
            y,
            vx,
            vy,
            w: bw,
            h: bh,
            theta,
        }
    }

    fn step(&mut self) {
        let (w, h) = (self.width, self.height);
        for i in 0..self.tracks.len() {
            let t = &mut self.tracks[i];
            t.x += t.vx;
            t.y += t.vy;
            // A track that no longer overlaps the image is replaced by one entering it, so
            // every frame has the same number of (possibly clipped) boxes.
            let gone = t.x + t.w / 2.0 <= 0.0
                || t.x - t.w / 2.0 >= w - 1.0
                || t.y + t.h / 2.0 <= 0.0
                || t.y - t.h / 2.0 >= h - 1.0;
            if gone {
                self.tracks[i] = self.spawn(false);
            }
        }
    }

    fn header(&self, stamp_ns: u64) -> Header {
        Header {
            stamp: Time {
                sec: (stamp_ns / 1_000_000_000) as i32,
                nanosec: (stamp_ns % 1_000_000_000) as u32,
            },
            frame_id: self.o.camera.frame_id().into(),
        }
    }

    fn detections(&mut self, header: &Header) -> Detection2DArray {
        const CLASSES: [&str; 4] = ["car", "pedestrian", "cyclist", "truck"];
        let mut detections = Vec::with_capacity(self.tracks.len());
        for t in &self.tracks {
            let score = self.rng.random_range(0.3..0.99);
            detections.push(Detection2D {
                header: header.clone(),
                results: vec![ObjectHypothesisWithPose {
                    hypothesis: ObjectHypothesis {
                        class_id: CLASSES[(t.id % 4) as usize].into(),
                        score,
                    },
                    ..Default::default()
                }],
                bbox: BoundingBox2D {
                    center: Pose2D {
                        position: Point2D { x: t.x, y: t.y },
                        theta: t.theta,
                    },
                    size_x: t.w,
                    size_y: t.h,
                },
                id: t.id.to_string(),
            });
        }
        Detection2DArray {
            header: header.clone(),
            detections,
        }
    }

    fn image(&self, header: &Header) -> Image {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut data = vec![0u8; w * h * 3];
        for (y, row) in data.chunks_exact_mut(w * 3).enumerate() {
            for (x, px) in row.chunks_exact_mut(3).enumerate() {
                px.copy_from_slice(&[(x * 255 / w.max(1)) as u8, (y * 255 / h.max(1)) as u8, 96]);
            }
        }
        for t in &self.tracks {
            let (x0, x1) = (
                (t.x - t.w / 2.0).max(0.0) as usize,
                ((t.x + t.w / 2.0).max(0.0) as usize).min(w),
            );
            let (y0, y1) = (
                (t.y - t.h / 2.0).max(0.0) as usize,
                ((t.y + t.h / 2.0).max(0.0) as usize).min(h),
            );
            let c = [
                (t.id * 67 % 256) as u8,
                (t.id * 151 % 256) as u8,
                (t.id * 29 % 256) as u8,
            ];
            for y in y0..y1 {
                for x in x0..x1 {
                    data[(y * w + x) * 3..][..3].copy_from_slice(&c);
                }
            }
        }
        Image {
            header: header.clone(),
            height: h as u32,
            width: w as u32,
            encoding: "rgb8".into(),
            is_bigendian: 0,
            step: (w * 3) as u32,
            data,
        }
    }

    /// The frame's image, raw or compressed.
    fn image_message(&self, header: &Header, log_time: u64) -> Result<SynthMessage, SynthError> {
        let image = self.image(header);
        let (topic, type_name, data) = match self.o.compressed {
            None => (
                self.o.topic_image.clone(),
                Image::TYPE_NAME,
                msgs::encode(&image)?,
            ),
            Some(codec) => (
                format!("{}/compressed", self.o.topic_image),
                CompressedImage::TYPE_NAME,
                msgs::encode(&compress(&image, codec).map_err(SynthError::Compress)?)?,
            ),
        };
        Ok(SynthMessage {
            topic,
            type_name,
            log_time,
            data,
        })
    }

    /// The next frame's messages (camera info, image, detections), or `None` at the end.
    pub fn next_frame(&mut self) -> Option<Result<Vec<SynthMessage>, SynthError>> {
        if self.frame >= self.o.frames {
            return None;
        }
        let stamp = START_NS + u64::from(self.frame) * PERIOD_NS;
        let header = self.header(stamp);
        let mut info = self.info.clone();
        info.header = header.clone();
        let detections = self.detections(&header);
        let mut out = Vec::with_capacity(3);
        let result = (|| {
            out.push(SynthMessage {
                topic: self.o.topic_camera_info.clone(),
                type_name: "sensor_msgs/msg/CameraInfo",
                log_time: stamp,
                data: msgs::encode(&info)?,
            });
            if self.o.images {
                out.push(self.image_message(&header, stamp + 1_000_000)?);
            }
            out.push(SynthMessage {
                topic: self.o.topic_detections.clone(),
                type_name: "vision_msgs/msg/Detection2DArray",
                log_time: stamp + DETECTION_DELAY_NS,
                data: msgs::encode(&detections)?,
            });
            Ok(())
        })();
        self.frame += 1;
        self.step();
        Some(result.map(|()| out))
    }
}
