//! What happened to every input, by reason: the numbers behind diagnostics and summaries.

use serde::Serialize;

/// Monotonic counters of one pipeline.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct Counters {
    /// Detection messages received (one per camera frame).
    pub frames_in: u64,
    /// Frames encoded and emitted.
    pub frames_out: u64,
    pub rois_encoded: u64,
    pub camera_infos_in: u64,
    pub images_in: u64,
    /// Boxes dropped: non-finite coordinates.
    pub boxes_invalid_nonfinite: u64,
    /// Boxes dropped: non-positive size (after clipping).
    pub boxes_invalid_empty: u64,
    /// Boxes dropped beyond `limits.max_rois` or `limits.max_frame_bytes`.
    pub boxes_over_limit: u64,
    /// Frames skipped: no camera info for them (none yet, or no exact stamp match).
    pub skipped_no_camera_info: u64,
    /// Frames skipped: their camera info is not a usable calibration.
    pub skipped_bad_calibration: u64,
    /// Frames published without crops: crops are on and no image matched the stamp.
    pub crops_no_image: u64,
    /// Frames published without crops: the image could not be cropped (encoding, layout).
    pub crops_failed: u64,
    /// Compressed images that did not decode (corrupt, truncated, over the limits, a
    /// format that is not what the data is); also in `inputs_bad_payload` and `crops_failed`.
    pub images_undecodable: u64,
    /// Detection messages that could not be decoded.
    pub skipped_bad_payload: u64,
    /// Camera info or image messages that could not be decoded.
    pub inputs_bad_payload: u64,
    /// Inputs dropped because a bounded queue was full (oldest first).
    pub queue_drops: u64,
    /// Detections older than a frame already emitted.
    pub out_of_order: u64,
    /// Sample points beyond a lens's fold (encoded at the edge of the modelled field).
    pub points_beyond_fold: u64,
}

impl Counters {
    /// `(name, value)` of every counter, in declaration order.
    pub fn pairs(&self) -> Vec<(&'static str, u64)> {
        vec![
            ("frames_in", self.frames_in),
            ("frames_out", self.frames_out),
            ("rois_encoded", self.rois_encoded),
            ("camera_infos_in", self.camera_infos_in),
            ("images_in", self.images_in),
            ("boxes_invalid_nonfinite", self.boxes_invalid_nonfinite),
            ("boxes_invalid_empty", self.boxes_invalid_empty),
            ("boxes_over_limit", self.boxes_over_limit),
            ("skipped_no_camera_info", self.skipped_no_camera_info),
            ("skipped_bad_calibration", self.skipped_bad_calibration),
            ("crops_no_image", self.crops_no_image),
            ("crops_failed", self.crops_failed),
            ("images_undecodable", self.images_undecodable),
            ("skipped_bad_payload", self.skipped_bad_payload),
            ("inputs_bad_payload", self.inputs_bad_payload),
            ("queue_drops", self.queue_drops),
            ("out_of_order", self.out_of_order),
            ("points_beyond_fold", self.points_beyond_fold),
        ]
    }
}
