//! `FrameAssembler`: matches detections with camera info (and, for crops, the image) by
//! `header.stamp`, in bounded queues, and releases frames in stamp order.
//!
//! Message-filters semantics, without a clock: a frame waits until what it needs has arrived
//! or can no longer arrive (a newer message of that input came instead), then it is released
//! or dropped with a reason. Queues drop their oldest entry when full, and count it.

use std::collections::VecDeque;
use std::sync::Arc;

use super::config::CameraInfoPolicy;
use super::counters::Counters;
use super::inputs::HeldImage;
use crate::msgs::detection_boxes::DetectionBoxes;
use crate::msgs::sensor_msgs::CameraInfo;

/// The largest detections buffers kept for reuse: some 20 000 boxes (a frame of a few
/// hundred boxes takes a few tens of KiB).
pub const SPARE_MAX_BYTES: usize = 1 << 20;

/// Everything one frame needs, matched.
#[derive(Debug, Clone)]
pub struct AssembledFrame {
    pub detections: DetectionBoxes,
    /// Log time (ns) of the detections message, carried to the output.
    pub log_time: u64,
    pub camera_info: Arc<CameraInfo>,
    /// As received: decoded when the frame is emitted.
    pub image: Option<HeldImage>,
}

/// The lengths of the assembler's queues. Each stays within `sync.queue_size`, detections
/// within twice that between two calls that take frames out.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct QueueLengths {
    pub detections: usize,
    pub images: usize,
    pub camera_infos: usize,
}

#[derive(Debug)]
pub struct FrameAssembler {
    policy: CameraInfoPolicy,
    slop_ns: i64,
    queue_size: usize,
    need_image: bool,
    latest_info: Option<Arc<CameraInfo>>,
    /// The `camera_info_url` calibration, used until a camera info arrives.
    fallback_info: Option<Arc<CameraInfo>>,
    /// Camera infos by stamp (exact policy only), oldest first.
    infos: VecDeque<Arc<CameraInfo>>,
    images: VecDeque<HeldImage>,
    /// Detections waiting, sorted by stamp (arrival order among equal stamps).
    pending: VecDeque<(DetectionBoxes, u64)>,
    /// Emptied detections whose buffers the next messages reuse.
    spare: Vec<DetectionBoxes>,
    last_emitted: Option<i64>,
    /// Set by `finish`: nothing more will arrive, so waiting frames are released or dropped.
    finished: bool,
}

enum Verdict {
    Ready,
    Wait,
    Drop,
}

impl FrameAssembler {
    pub fn new(policy: CameraInfoPolicy, slop_ms: f64, queue_size: u32, need_image: bool) -> Self {
        Self {
            policy,
            // Saturating: a huge slop means "any image", never an overflow.
            slop_ns: (slop_ms * 1e6).round() as i64,
            queue_size: queue_size.max(1) as usize,
            need_image,
            latest_info: None,
            fallback_info: None,
            infos: VecDeque::new(),
            images: VecDeque::new(),
            pending: VecDeque::new(),
            spare: Vec::new(),
            last_emitted: None,
            finished: false,
        }
    }

    /// What each queue holds now: detections waiting, images, camera infos (exact policy).
    pub fn queue_lengths(&self) -> QueueLengths {
        QueueLengths {
            detections: self.pending.len(),
            images: self.images.len(),
            camera_infos: self.infos.len(),
        }
    }

    /// Uses `info` when no CameraInfo message arrives (parameter `camera_info_url`).
    pub fn set_fallback_camera_info(&mut self, info: CameraInfo) {
        let info = Arc::new(info);
        self.fallback_info = Some(info.clone());
        if self.latest_info.is_none() {
            self.latest_info = Some(info);
        }
    }

    pub fn push_camera_info(&mut self, info: CameraInfo, c: &mut Counters) {
        let info = Arc::new(info);
        if self.policy == CameraInfoPolicy::Exact {
            let stamp = info.header.stamp.as_nanos();
            let at = self
                .infos
                .partition_point(|i| i.header.stamp.as_nanos() <= stamp);
            self.infos.insert(at, info.clone());
            if self.infos.len() > self.queue_size {
                self.infos.pop_front();
                c.queue_drops += 1;
            }
        }
        self.latest_info = Some(info);
    }

    pub fn push_image(&mut self, image: HeldImage, c: &mut Counters) {
        let stamp = image.stamp_ns();
        let at = self.images.partition_point(|i| i.stamp_ns() <= stamp);
        self.images.insert(at, image);
        if self.images.len() > self.queue_size {
            self.images.pop_front();
            c.queue_drops += 1;
        }
    }

    /// Detections to fill, with buffers a past frame left when there is one.
    pub fn spare_detections(&mut self) -> DetectionBoxes {
        self.spare.pop().unwrap_or_default()
    }

    /// Detections done with: their buffers serve a later message. At most as many are kept
    /// as can wait at once, and none grown past [`SPARE_MAX_BYTES`] by a huge message (which
    /// would otherwise stay allocated after it).
    pub fn give_back(&mut self, mut det: DetectionBoxes) {
        if self.spare.len() <= 2 * self.queue_size && det.capacity_bytes() <= SPARE_MAX_BYTES {
            det.clear();
            self.spare.push(det);
        }
    }

    pub fn push_detections(&mut self, det: DetectionBoxes, log_time: u64, c: &mut Counters) {
        let stamp = det.header.stamp.as_nanos();
        if self.last_emitted.is_some_and(|last| stamp < last) {
            c.out_of_order += 1;
            self.give_back(det);
            return;
        }
        let at = self
            .pending
            .partition_point(|(d, _)| d.header.stamp.as_nanos() <= stamp);
        self.pending.insert(at, (det, log_time));
        // Full: the oldest frame stops waiting. `pop_ready` publishes it without crops if only
        // its image is missing, else drops it (counted either way). If nobody pops, the queue
        // still never holds more than twice its size.
        if self.pending.len() > 2 * self.queue_size {
            if let Some((dropped, _)) = self.pending.pop_front() {
                self.give_back(dropped);
            }
            c.queue_drops += 1;
        }
    }

    /// No more input: frames still waiting are released if complete, else dropped.
    pub fn finish(&mut self) {
        self.finished = true;
    }

    /// The input starts over (`replay --loop`): queues emptied, stamps may begin again
    /// from the start. A camera info given by `camera_info_url` stays.
    pub fn restart(&mut self) {
        self.latest_info = self.fallback_info.clone();
        self.infos.clear();
        self.images.clear();
        while let Some((det, _)) = self.pending.pop_front() {
            self.give_back(det);
        }
        self.last_emitted = None;
        self.finished = false;
    }

    fn info_for(&self, stamp: i64) -> (Option<Arc<CameraInfo>>, bool) {
        match self.policy {
            CameraInfoPolicy::Latest => (self.latest_info.clone(), false),
            CameraInfoPolicy::Exact => {
                let found = self
                    .infos
                    .iter()
                    .find(|i| i.header.stamp.as_nanos() == stamp)
                    .cloned();
                let hopeless = self
                    .infos
                    .back()
                    .is_some_and(|i| i.header.stamp.as_nanos() > stamp);
                (found, hopeless)
            }
        }
    }

    /// Index of the image closest to `stamp` within the slop (earlier one on ties), and
    /// whether no such image can still arrive.
    fn image_for(&self, stamp: i64) -> (Option<usize>, bool) {
        let mut best: Option<(usize, i64)> = None;
        for (i, img) in self.images.iter().enumerate() {
            let d = (img.stamp_ns() - stamp).abs();
            if d <= self.slop_ns && best.is_none_or(|(_, bd)| d < bd) {
                best = Some((i, d));
            }
        }
        let hopeless = self
            .images
            .back()
            .is_some_and(|i| i.stamp_ns() > stamp.saturating_add(self.slop_ns));
        (best.map(|(i, _)| i), hopeless)
    }

    /// The next frame in stamp order, if one is complete. Frames that can no longer be
    /// completed are dropped (and counted) on the way.
    pub fn pop_ready(&mut self, c: &mut Counters) -> Option<AssembledFrame> {
        loop {
            let (det, _) = self.pending.front()?;
            let stamp = det.header.stamp.as_nanos();
            let (info, info_hopeless) = self.info_for(stamp);
            let (image, image_hopeless) = if self.need_image {
                self.image_for(stamp)
            } else {
                (None, false)
            };
            // More waiting than the queue holds: the oldest stops waiting.
            let overflowing = self.pending.len() > self.queue_size;
            let verdict = match (&info, self.need_image, image) {
                (None, _, _) if overflowing => {
                    c.queue_drops += 1;
                    Verdict::Drop
                }
                (None, _, _) if info_hopeless || self.finished => {
                    c.skipped_no_camera_info += 1;
                    Verdict::Drop
                }
                (Some(_), true, None) if overflowing => {
                    c.crops_no_image += 1;
                    Verdict::Ready
                }
                (None, _, _) => Verdict::Wait,
                // The image will not come: publish the encodings without crops.
                (Some(_), true, None) if image_hopeless || self.finished => {
                    c.crops_no_image += 1;
                    Verdict::Ready
                }
                (Some(_), true, None) => Verdict::Wait,
                _ => Verdict::Ready,
            };
            match verdict {
                Verdict::Wait => return None,
                Verdict::Drop => {
                    if let Some((dropped, _)) = self.pending.pop_front() {
                        self.give_back(dropped);
                    }
                }
                Verdict::Ready => {
                    let (detections, log_time) = self.pending.pop_front()?;
                    let image = image.and_then(|i| self.images.remove(i));
                    // Older images and infos can serve no later frame.
                    while self
                        .images
                        .front()
                        .is_some_and(|i| i.stamp_ns() < stamp.saturating_sub(self.slop_ns))
                    {
                        self.images.pop_front();
                    }
                    while self
                        .infos
                        .front()
                        .is_some_and(|i| i.header.stamp.as_nanos() < stamp)
                    {
                        self.infos.pop_front();
                    }
                    self.last_emitted = Some(stamp);
                    return Some(AssembledFrame {
                        detections,
                        log_time,
                        camera_info: info?,
                        image,
                    });
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::builtin_interfaces::Time;
    use crate::msgs::sensor_msgs::Image;
    use crate::msgs::std_msgs::Header;

    fn hdr(sec: i32) -> Header {
        Header {
            stamp: Time { sec, nanosec: 0 },
            frame_id: String::new(),
        }
    }
    fn det(sec: i32) -> DetectionBoxes {
        let mut d = DetectionBoxes::default();
        d.header = hdr(sec);
        d
    }
    fn info(sec: i32) -> CameraInfo {
        CameraInfo {
            header: hdr(sec),
            ..CameraInfo::default()
        }
    }

    #[test]
    fn latest_policy_waits_for_the_first_info_then_releases_in_order() {
        let mut c = Counters::default();
        let mut a = FrameAssembler::new(CameraInfoPolicy::Latest, 0.0, 10, false);
        a.push_detections(det(2), 2, &mut c);
        a.push_detections(det(1), 1, &mut c);
        assert!(a.pop_ready(&mut c).is_none());
        a.push_camera_info(info(0), &mut c);
        assert_eq!(a.pop_ready(&mut c).map(|f| f.log_time), Some(1));
        assert_eq!(a.pop_ready(&mut c).map(|f| f.log_time), Some(2));
        a.push_detections(det(1), 9, &mut c);
        assert_eq!(c.out_of_order, 1);
    }

    #[test]
    fn exact_policy_drops_frames_whose_info_cannot_come() {
        let mut c = Counters::default();
        let mut a = FrameAssembler::new(CameraInfoPolicy::Exact, 0.0, 10, false);
        a.push_detections(det(1), 1, &mut c);
        a.push_detections(det(2), 2, &mut c);
        a.push_camera_info(info(2), &mut c);
        let f = a.pop_ready(&mut c).expect("frame 2");
        assert_eq!(f.camera_info.header.stamp.sec, 2);
        assert_eq!(c.skipped_no_camera_info, 1);
    }

    #[test]
    fn images_match_within_slop_and_queues_are_bounded() {
        let mut c = Counters::default();
        let mut a = FrameAssembler::new(CameraInfoPolicy::Latest, 100.0, 2, true);
        a.push_camera_info(info(0), &mut c);
        for s in 1..=3 {
            a.push_detections(det(s), s as u64, &mut c);
        }
        let mut img = Image {
            header: hdr(2),
            ..Image::default()
        };
        img.header.stamp.nanosec = 50_000_000;
        a.push_image(HeldImage::Decoded(img), &mut c);
        // Three frames for a queue of two: the oldest stops waiting for its image and goes
        // out without crops; nothing is lost.
        let f = a.pop_ready(&mut c).expect("frame 1, without an image");
        assert_eq!(
            (f.log_time, f.image.is_none(), c.crops_no_image),
            (1, true, 1)
        );
        assert_eq!(c.queue_drops, 0);
        let f = a.pop_ready(&mut c).expect("frame 2");
        assert_eq!(f.log_time, 2);
        assert!(f.image.is_some());
        a.finish();
        let f = a.pop_ready(&mut c).expect("frame 3, without an image");
        assert!(f.image.is_none());
        assert_eq!(c.crops_no_image, 2);
    }

    #[test]
    fn detections_buffers_come_back_emptied_and_are_kept_within_the_queues_bound() {
        use crate::msgs::vision_msgs::BoundingBox2D;
        let mut c = Counters::default();
        let mut a = FrameAssembler::new(CameraInfoPolicy::Latest, 0.0, 2, false);
        a.push_camera_info(info(0), &mut c);
        // Ten frames for a queue of two: the overflow's dropped frames give theirs back too.
        for s in 1..=10 {
            let mut d = a.spare_detections();
            assert!(
                d.is_empty() && d.header.frame_id.is_empty(),
                "frame {s}: emptied"
            );
            d.header = hdr(s);
            d.header.frame_id.push_str("camera");
            d.push(BoundingBox2D::default(), "an id");
            a.push_detections(d, s as u64, &mut c);
        }
        while let Some(f) = a.pop_ready(&mut c) {
            a.give_back(f.detections);
        }
        for _ in 0..20 {
            a.give_back(DetectionBoxes::default());
        }
        assert_eq!(a.spare.len(), 2 * 2 + 1);
        assert!(
            a.spare
                .iter()
                .all(|d| d.is_empty() && d.header == Header::default())
        );
        // A buffer a huge message grew is let go, not kept.
        let mut a = FrameAssembler::new(CameraInfoPolicy::Latest, 0.0, 2, false);
        let mut huge = DetectionBoxes::default();
        huge.push(BoundingBox2D::default(), &"x".repeat(SPARE_MAX_BYTES));
        a.give_back(huge);
        let mut small = DetectionBoxes::default();
        small.push(BoundingBox2D::default(), "an id");
        a.give_back(small);
        assert_eq!(a.spare.len(), 1);
        assert!(a.spare[0].capacity_bytes() < SPARE_MAX_BYTES);
    }
}
