//! `Parameters`: every parameter of SPEC §5 with its default and checked range.

use super::param_types::{OutputHistory, ParamError, QosInput, err};
use super::qos_overrides::QosOverrides;
use crate::encoding::{
    Aspect, DenseShape, EncodingKind, EncodingParams, Interpolation, Outside, RegionPolicy,
    TensorNorm,
};
use crate::geometry::LensMode;
use crate::pipeline::{CameraInfoPolicy, CropFormat, ImageTransport, Mode, PipelineConfig};

/// All node parameters, with SPEC §5's defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameters {
    pub mode: Mode,
    pub encoding: EncodingParams,
    pub lens: LensMode,
    pub image_is_rectified: bool,
    /// Alias of `roi_outside` (true: clip, false: keep), kept in step by the table.
    pub clip_boxes: bool,
    pub roi_aspect: Aspect,
    pub roi_scale: f64,
    pub roi_outside: Outside,
    pub crops_pad_value: u32,
    pub crops_enabled: bool,
    pub crops_height: u32,
    pub crops_width: u32,
    pub crops_interpolation: Interpolation,
    pub crops_format: CropFormat,
    pub crops_mean: [f64; 3],
    pub crops_std: [f64; 3],
    pub camera_info_policy: CameraInfoPolicy,
    pub camera_info_url: String,
    pub sync_slop_ms: f64,
    pub sync_queue_size: u32,
    pub topic_image: String,
    pub topic_camera_info: String,
    pub topic_detections: String,
    pub topic_output: String,
    pub qos_input: QosInput,
    /// History depth of the input subscriptions.
    pub qos_input_depth: u32,
    pub qos_output_history: OutputHistory,
    /// Frames the output writer holds for repairs.
    pub qos_output_depth: u32,
    pub transport_ros2: bool,
    pub transport_iceoryx2: bool,
    pub iceoryx2_service: String,
    pub iceoryx2_max_subscribers: u32,
    pub iceoryx2_buffer_size: u32,
    pub max_rois: u32,
    pub max_frame_bytes: u64,
    /// The largest input message or MCAP record accepted.
    pub max_message_bytes: u64,
    pub max_image_pixels: u64,
    pub image_transport: ImageTransport,
    pub use_sim_time: bool,
    /// `qos_overrides.<topic>.<endpoint>.<policy>` given (start-up).
    pub qos_overrides: QosOverrides,
    /// Write Foxglove image annotations of the ROIs next to the encodings.
    pub annotations_enabled: bool,
}

impl Default for Parameters {
    fn default() -> Self {
        Self {
            mode: Mode::Sparse,
            encoding: EncodingParams::default(),
            lens: LensMode::Auto,
            image_is_rectified: false,
            clip_boxes: true,
            roi_aspect: Aspect::Stretch,
            roi_scale: 1.0,
            roi_outside: Outside::Clip,
            crops_pad_value: 0,
            crops_enabled: false,
            crops_height: 224,
            crops_width: 224,
            crops_interpolation: Interpolation::Bilinear,
            crops_format: CropFormat::Image,
            crops_mean: [0.0; 3],
            crops_std: [1.0; 3],
            camera_info_policy: CameraInfoPolicy::Latest,
            camera_info_url: String::new(),
            sync_slop_ms: 0.0,
            sync_queue_size: 10,
            topic_image: "/camera/image_raw".into(),
            topic_camera_info: "/camera/camera_info".into(),
            topic_detections: "/detections".into(),
            topic_output: "/kpe/encodings".into(),
            qos_input: QosInput::SensorData,
            qos_input_depth: 10,
            qos_output_history: OutputHistory::KeepLast,
            qos_output_depth: 30,
            transport_ros2: true,
            transport_iceoryx2: false,
            iceoryx2_service: "kpe/encodings".into(),
            iceoryx2_max_subscribers: 8,
            iceoryx2_buffer_size: 2,
            max_rois: 4096,
            max_frame_bytes: 256 * 1024 * 1024,
            max_message_bytes: 256 * 1024 * 1024,
            // SPEC's 64 Mpx: 8K UHD (33 Mpx) and more.
            max_image_pixels: 64_000_000,
            image_transport: ImageTransport::Raw,
            use_sim_time: false,
            qos_overrides: QosOverrides::default(),
            annotations_enabled: false,
        }
    }
}

impl Parameters {
    /// The defaults of `replay` and `demo`: as the node's, with annotations on (a log is
    /// there to be looked at).
    pub fn replay_defaults() -> Self {
        Self {
            annotations_enabled: true,
            ..Self::default()
        }
    }
}

impl Parameters {
    /// Checks combinations no single value can; called once all values are in.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.encoding.kind == EncodingKind::Camconv && self.mode.sparse() {
            return Err(err("encoding", "camconv is dense-only: set mode to dense"));
        }
        Ok(())
    }

    /// The dense grid in use: the crop's pixel grid when crops are on (SPEC §3).
    pub fn dense_shape(&self) -> DenseShape {
        let mut d = self.encoding.dense;
        if self.crops_enabled {
            d.height = self.crops_height;
            d.width = self.crops_width;
        }
        d
    }

    /// The encoding options with the grid actually used.
    pub fn encoding_params(&self) -> EncodingParams {
        let mut e = self.encoding;
        e.dense = self.dense_shape();
        e
    }

    /// What the pipeline reads of these parameters.
    pub fn pipeline_config(&self) -> PipelineConfig {
        PipelineConfig {
            mode: self.mode,
            encoding: self.encoding_params(),
            lens: self.lens,
            image_is_rectified: self.image_is_rectified,
            region: RegionPolicy {
                aspect: self.roi_aspect,
                scale: self.roi_scale,
                outside: self.roi_outside,
            },
            pad_value: self.crops_pad_value.min(u32::from(u16::MAX)) as u16,
            crops: self.crops_enabled.then(|| self.dense_shape()),
            crop_filter: self.crops_interpolation,
            crop_tensor: (self.crops_format == CropFormat::Tensor).then_some(TensorNorm {
                mean: self.crops_mean,
                std: self.crops_std,
            }),
            camera_info_policy: self.camera_info_policy,
            sync_slop_ms: self.sync_slop_ms,
            sync_queue_size: self.sync_queue_size,
            max_rois: self.max_rois,
            max_frame_bytes: self.max_frame_bytes,
            max_message_bytes: self.max_message_bytes,
            image_transport: self.image_transport,
            max_image_pixels: self.max_image_pixels,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::parameter_names;

    #[test]
    fn every_name_round_trips_through_get_and_set() {
        let mut p = Parameters::default();
        for name in parameter_names() {
            let v = p.get(name).expect(name);
            p.set(name, &v).expect(name);
        }
        assert_eq!(p, Parameters::default());
    }

    #[test]
    fn bad_values_name_the_parameter_and_range() {
        let mut p = Parameters::default();
        let e = p.set_from_str("dense.height", "0").unwrap_err();
        assert_eq!(
            e.to_string(),
            "parameter 'dense.height': must be an integer in 1..=4096, got 0"
        );
        let e = p.set_from_str("mode", "sideways").unwrap_err();
        assert!(e.to_string().contains("sparse | dense | both"), "{e}");
        assert!(p.set_from_str("num_frequencies", "17").is_err());
        assert!(p.set_from_str("camconv.scale", "-1").is_err());
        assert!(p.set_from_str("clip_boxes", "maybe").is_err());
        assert!(p.set_from_str("no.such", "1").is_err());
        p.set_from_str("num_frequencies", "8").unwrap();
        assert_eq!(p.encoding.num_frequencies, 8);
    }

    #[test]
    fn camconv_needs_dense_mode() {
        let mut p = Parameters::default();
        p.set_from_str("encoding", "camconv").unwrap();
        assert!(p.validate().is_err());
        p.set_from_str("mode", "dense").unwrap();
        assert!(p.validate().is_ok());
    }
}
