//! The parameter table: every parameter of SPEC §5 once, with its documentation, what it
//! accepts, whether only start-up may set it, and the field it lives in. Parsing of files
//! and `-p`, the ROS 2 parameter services, `launch-configs/params/default.yaml` and the
//! README's table all come from here (tests hold the last two to it). Defaults are the
//! fields' own (`Parameters::default`). Adding a parameter: one row here plus its field.

use serde_yaml::Value;

use super::param_types::{NO_SUCH_PARAMETER, ParamError, err};
use super::param_value::{Kind, ParamValue, TextRule};
use super::parameters::Parameters;
use super::qos_overrides;
use crate::encoding::Outside;

/// One row of the table.
pub struct ParamSpec {
    pub name: &'static str,
    pub doc: &'static str,
    pub kind: Kind,
    /// Shapes ports, queues or the calibration source: a running node refuses a change.
    pub startup_only: bool,
    pub field: fn(&Parameters) -> &dyn ParamValue,
    pub field_mut: fn(&mut Parameters) -> &mut dyn ParamValue,
    /// Runs after a set: keeps an alias and the parameter it stands for in step.
    pub then: Option<fn(&mut Parameters)>,
}

impl std::fmt::Debug for ParamSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParamSpec")
            .field("name", &self.name)
            .finish()
    }
}

impl ParamSpec {
    /// What the parameter accepts, as the docs show it.
    pub fn accepts(&self) -> String {
        let p = Parameters::default();
        self.kind.describe(&(self.field)(&p).choices())
    }
}

macro_rules! row {
    ($name:literal, $($field:ident).+, $kind:expr, $startup:expr, $doc:literal) => {
        row!(@ $name, $($field).+, $kind, $startup, $doc, None)
    };
    ($name:literal, $($field:ident).+, $kind:expr, $startup:expr, $doc:literal, then $then:expr) => {
        row!(@ $name, $($field).+, $kind, $startup, $doc, Some($then as fn(&mut Parameters)))
    };
    (@ $name:literal, $($field:ident).+, $kind:expr, $startup:expr, $doc:literal, $then:expr) => {
        ParamSpec {
            name: $name,
            doc: $doc,
            kind: $kind,
            startup_only: $startup,
            field: |p| &p.$($field).+ as &dyn ParamValue,
            field_mut: |p| &mut p.$($field).+ as &mut dyn ParamValue,
            then: $then,
        }
    };
}

const START_UP: bool = true;
const RUNTIME: bool = false;
const fn int(min: u64, max: u64) -> Kind {
    Kind::Int { min, max }
}
const POSITIVE: Kind = Kind::Float {
    min: 0.0,
    inclusive: false,
    max: f64::INFINITY,
};
const NON_NEGATIVE: Kind = Kind::Float {
    min: 0.0,
    inclusive: true,
    max: f64::INFINITY,
};
const TOPIC: Kind = Kind::Text(TextRule::Topic);

/// Every parameter, in documentation order.
pub static PARAMETERS: &[ParamSpec] = &[
    row!(
        "mode",
        mode,
        Kind::Choice,
        RUNTIME,
        "What to compute per box: sparse (centre and 4 corners), dense (a grid over the box), or both."
    ),
    row!(
        "encoding",
        encoding.kind,
        Kind::Choice,
        RUNTIME,
        "kpe (sinusoids of viewing angles), image_location (of normalised pixel coordinates), camconv (dense only), ray (unit rays)."
    ),
    row!(
        "num_frequencies",
        encoding.num_frequencies,
        int(1, 16),
        RUNTIME,
        "Frequencies per angle, 2^0 .. 2^(L-1)."
    ),
    row!(
        "sparse_points",
        encoding.sparse_points,
        Kind::Choice,
        RUNTIME,
        "The sparse points: centre and corners, or the centre alone."
    ),
    row!(
        "dense.height",
        encoding.dense.height,
        int(1, 4096),
        RUNTIME,
        "Dense grid rows (the crop's rows when crops are on)."
    ),
    row!(
        "dense.width",
        encoding.dense.width,
        int(1, 4096),
        RUNTIME,
        "Dense grid columns."
    ),
    row!(
        "dense.align_corners",
        encoding.dense.align_corners,
        Kind::Bool,
        RUNTIME,
        "Sample on the box edges (true) or at cell centres (false)."
    ),
    row!(
        "dense.layout",
        encoding.dense.layout,
        Kind::Choice,
        RUNTIME,
        "Dense block layout."
    ),
    row!(
        "lens",
        lens,
        Kind::Choice,
        RUNTIME,
        "auto: undistort with CameraInfo's model; pinhole: ignore distortion (the paper's formula)."
    ),
    row!(
        "image_is_rectified",
        image_is_rectified,
        Kind::Bool,
        RUNTIME,
        "The image is rectified: use P instead of K and D."
    ),
    row!(
        "clip_boxes",
        clip_boxes,
        Kind::Bool,
        RUNTIME,
        "Alias of roi.outside: true is clip, false is keep.",
        then | p | p.roi_outside = if p.clip_boxes {
            Outside::Clip
        } else {
            Outside::Keep
        }
    ),
    row!(
        "camconv.scale",
        encoding.camconv_scale,
        POSITIVE,
        RUNTIME,
        "Cam-Conv's normalisation of centred pixel coordinates."
    ),
    row!(
        "roi.aspect",
        roi_aspect,
        Kind::Choice,
        RUNTIME,
        "The region's shape: the box (stretch), a square of its longer side, or the grid's aspect."
    ),
    row!(
        "roi.scale",
        roi_scale,
        Kind::Float {
            min: 0.05,
            inclusive: true,
            max: 20.0
        },
        RUNTIME,
        "Both sides of the region multiplied by this, about the box's centre."
    ),
    row!(
        "roi.outside",
        roi_outside,
        Kind::Choice,
        RUNTIME,
        "A region past the image: clip it, keep it (crop padded), or paper (crop padded, encodings clipped).",
        then | p | p.clip_boxes = p.roi_outside == Outside::Clip
    ),
    row!(
        "crops.enabled",
        crops_enabled,
        Kind::Bool,
        START_UP,
        "Crop and resize each box from the image; the dense grid is then the crop's pixel grid."
    ),
    row!(
        "crops.height",
        crops_height,
        int(1, 4096),
        RUNTIME,
        "Crop rows."
    ),
    row!(
        "crops.width",
        crops_width,
        int(1, 4096),
        RUNTIME,
        "Crop columns."
    ),
    row!(
        "crops.pad_value",
        crops_pad_value,
        int(0, 65535),
        RUNTIME,
        "Every channel of crop samples outside the image (keep and paper); 8-bit crops saturate at 255."
    ),
    row!(
        "crops.interpolation",
        crops_interpolation,
        Kind::Choice,
        RUNTIME,
        "bilinear, bicubic (Keys a = -0.75, OpenCV's INTER_CUBIC) or area (box filter when shrinking)."
    ),
    row!(
        "crops.format",
        crops_format,
        Kind::Choice,
        RUNTIME,
        "Crops in shared memory: image (bytes) or tensor (float32 CHW RGB or mono, normalised); messages keep the image."
    ),
    row!(
        "crops.mean",
        crops_mean,
        Kind::Triple {
            min: f64::NEG_INFINITY,
            inclusive: true
        },
        RUNTIME,
        "Per-channel mean (R, G, B; mono uses the first) subtracted from pixel / max in tensors."
    ),
    row!(
        "crops.std",
        crops_std,
        Kind::Triple {
            min: 0.0,
            inclusive: false
        },
        RUNTIME,
        "Per-channel standard deviation the tensor divides by (each > 0)."
    ),
    row!(
        "camera_info_policy",
        camera_info_policy,
        Kind::Choice,
        START_UP,
        "latest (camera info is often latched) or exact (the detections' own stamp)."
    ),
    row!(
        "camera_info_url",
        camera_info_url,
        Kind::Text(TextRule::FileUrlOrEmpty),
        START_UP,
        "Calibration YAML used until a CameraInfo arrives."
    ),
    row!(
        "sync.slop_ms",
        sync_slop_ms,
        NON_NEGATIVE,
        START_UP,
        "Image to detections stamp tolerance in ms; 0 means exact."
    ),
    row!(
        "sync.queue_size",
        sync_queue_size,
        int(1, 1000),
        START_UP,
        "Messages kept per input; the oldest is dropped and counted when full."
    ),
    row!(
        "image_transport",
        image_transport,
        Kind::Choice,
        START_UP,
        "How images arrive, as image_transport names it: raw (sensor_msgs/Image on topics.image) or compressed (sensor_msgs/CompressedImage, JPEG or PNG, on <topics.image>/compressed)."
    ),
    row!(
        "topics.image",
        topic_image,
        TOPIC,
        START_UP,
        "Input image (only with crops)."
    ),
    row!(
        "topics.camera_info",
        topic_camera_info,
        TOPIC,
        START_UP,
        "Input sensor_msgs/CameraInfo."
    ),
    row!(
        "topics.detections",
        topic_detections,
        TOPIC,
        START_UP,
        "Input vision_msgs/Detection2DArray."
    ),
    row!(
        "topics.output",
        topic_output,
        TOPIC,
        START_UP,
        "Output kpe_msgs/RoiEncodingArray."
    ),
    row!(
        "qos.input",
        qos_input,
        Kind::Choice,
        START_UP,
        "Input QoS: sensor_data (best effort) or reliable."
    ),
    row!(
        "qos.input_depth",
        qos_input_depth,
        int(1, 10000),
        START_UP,
        "History depth of the input subscriptions."
    ),
    row!(
        "qos.output_history",
        qos_output_history,
        Kind::Choice,
        START_UP,
        "keep_last (a newer frame replaces the oldest, acknowledged or not) or keep_all."
    ),
    row!(
        "qos.output_depth",
        qos_output_depth,
        int(1, 10000),
        START_UP,
        "Frames the output keeps for repairs (keep_all: unacknowledged ones)."
    ),
    row!(
        "transport.ros2",
        transport_ros2,
        Kind::Bool,
        START_UP,
        "Publish kpe_msgs/RoiEncodingArray over ROS 2."
    ),
    row!(
        "transport.iceoryx2",
        transport_iceoryx2,
        Kind::Bool,
        START_UP,
        "Publish each frame to iceoryx2 shared memory."
    ),
    row!(
        "iceoryx2.service",
        iceoryx2_service,
        Kind::Text(TextRule::ServiceName),
        START_UP,
        "Shared-memory publish-subscribe service."
    ),
    row!(
        "iceoryx2.max_subscribers",
        iceoryx2_max_subscribers,
        int(1, 1024),
        START_UP,
        "Shared-memory subscribers the service admits."
    ),
    row!(
        "iceoryx2.buffer_size",
        iceoryx2_buffer_size,
        int(1, 1024),
        START_UP,
        "Samples kept per shared-memory subscriber."
    ),
    row!(
        "limits.max_rois",
        max_rois,
        int(1, 1 << 20),
        RUNTIME,
        "Boxes per frame; extra ones are dropped and counted."
    ),
    row!(
        "limits.max_frame_bytes",
        max_frame_bytes,
        int(1024, 1 << 40),
        RUNTIME,
        "Cap on one frame's output; boxes beyond it are dropped and counted."
    ),
    row!(
        "limits.max_message_bytes",
        max_message_bytes,
        int(1024, 1 << 40),
        RUNTIME,
        "Largest input message or MCAP record accepted."
    ),
    row!(
        "limits.max_image_pixels",
        max_image_pixels,
        int(1, 1 << 40),
        RUNTIME,
        "Most pixels a compressed image may decode to (width x height, read from its header before anything is allocated); a bigger one is a counted problem and its frame goes out without crops."
    ),
    row!(
        "use_sim_time",
        use_sim_time,
        Kind::Bool,
        RUNTIME,
        "Stamp diagnostics and rosout from /clock (rosgraph_msgs/msg/Clock) and give rates per simulated second; subscribed at start-up (managed: at configure); output stamps are always the inputs'."
    ),
    row!(
        "annotations.enabled",
        annotations_enabled,
        Kind::Bool,
        START_UP,
        "Write /kpe/annotations (foxglove_msgs/msg/ImageAnnotations: each ROI's outline and label) next to the encodings; replay and demo default to true."
    ),
];

/// The row of `name`.
pub fn spec(name: &str) -> Option<&'static ParamSpec> {
    PARAMETERS.iter().find(|s| s.name == name)
}

/// Every parameter name, in documentation order.
pub fn parameter_names() -> impl Iterator<Item = &'static str> {
    PARAMETERS.iter().map(|s| s.name)
}

/// Setting and reading a parameter by name goes through the table.
impl Parameters {
    /// Sets one parameter from a YAML value (what `-p name:=value` and parameter files give).
    pub fn set(&mut self, name: &str, v: &Value) -> Result<(), ParamError> {
        if name.starts_with(qos_overrides::PREFIX) {
            return self.qos_overrides.set(name, v);
        }
        let spec = spec(name).ok_or_else(|| err(name, NO_SUCH_PARAMETER))?;
        (spec.field_mut)(self).set_yaml(name, &spec.kind, v)?;
        if let Some(then) = spec.then {
            then(self);
        }
        Ok(())
    }

    /// Sets a parameter from the text of `-p name:=value`, read as YAML like ROS 2 does.
    pub fn set_from_str(&mut self, name: &str, value: &str) -> Result<(), ParamError> {
        let v: Value =
            serde_yaml::from_str(value).unwrap_or_else(|_| Value::String(value.to_string()));
        self.set(name, &v)
    }

    /// The current value of a parameter as YAML, for listings and the parameter services.
    pub fn get(&self, name: &str) -> Option<Value> {
        if name.starts_with(qos_overrides::PREFIX) {
            return self.qos_overrides.get(name);
        }
        spec(name).map(|s| (s.field)(self).to_yaml())
    }
}
