//! `Parameters`: every parameter of SPEC §5 with its default and checked range.

use serde_yaml::Value;
use thiserror::Error;

use crate::encoding::{DenseLayout, DenseShape, EncodingKind, EncodingParams, SparsePoints};
use crate::geometry::LensMode;

/// A bad parameter: which one, and what it accepts.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("parameter '{name}': {message}")]
pub struct ParamError {
    pub name: String,
    pub message: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    #[default]
    Sparse,
    Dense,
    Both,
}

impl Mode {
    pub fn sparse(self) -> bool {
        matches!(self, Mode::Sparse | Mode::Both)
    }
    pub fn dense(self) -> bool {
        matches!(self, Mode::Dense | Mode::Both)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CameraInfoPolicy {
    /// Use the latest CameraInfo received (camera info is often latched or slow).
    #[default]
    Latest,
    /// Use only a CameraInfo with the detections' exact stamp.
    Exact,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QosInput {
    #[default]
    SensorData,
    Reliable,
}

/// All node parameters, with SPEC §5's defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameters {
    pub mode: Mode,
    pub encoding: EncodingParams,
    pub lens: LensMode,
    pub image_is_rectified: bool,
    pub clip_boxes: bool,
    pub crops_enabled: bool,
    pub crops_height: u32,
    pub crops_width: u32,
    pub camera_info_policy: CameraInfoPolicy,
    pub camera_info_url: String,
    pub sync_slop_ms: f64,
    pub sync_queue_size: u32,
    pub topic_image: String,
    pub topic_camera_info: String,
    pub topic_detections: String,
    pub topic_output: String,
    pub qos_input: QosInput,
    pub transport_ros2: bool,
    pub transport_iceoryx2: bool,
    pub iceoryx2_service: String,
    pub iceoryx2_max_subscribers: u32,
    pub iceoryx2_buffer_size: u32,
    pub max_rois: u32,
    pub max_frame_bytes: u64,
    /// The largest input message or MCAP record accepted.
    pub max_message_bytes: u64,
    pub use_sim_time: bool,
}

impl Default for Parameters {
    fn default() -> Self {
        Self {
            mode: Mode::Sparse,
            encoding: EncodingParams::default(),
            lens: LensMode::Auto,
            image_is_rectified: false,
            clip_boxes: true,
            crops_enabled: false,
            crops_height: 224,
            crops_width: 224,
            camera_info_policy: CameraInfoPolicy::Latest,
            camera_info_url: String::new(),
            sync_slop_ms: 0.0,
            sync_queue_size: 10,
            topic_image: "/camera/image_raw".into(),
            topic_camera_info: "/camera/camera_info".into(),
            topic_detections: "/detections".into(),
            topic_output: "/kpe/encodings".into(),
            qos_input: QosInput::SensorData,
            transport_ros2: true,
            transport_iceoryx2: false,
            iceoryx2_service: "kpe/encodings".into(),
            iceoryx2_max_subscribers: 8,
            iceoryx2_buffer_size: 2,
            max_rois: 4096,
            max_frame_bytes: 256 * 1024 * 1024,
            max_message_bytes: 256 * 1024 * 1024,
            use_sim_time: false,
        }
    }
}

/// Every parameter name, in documentation order.
pub const PARAMETER_NAMES: &[&str] = &[
    "mode",
    "encoding",
    "num_frequencies",
    "sparse_points",
    "dense.height",
    "dense.width",
    "dense.align_corners",
    "dense.layout",
    "lens",
    "image_is_rectified",
    "clip_boxes",
    "camconv.scale",
    "crops.enabled",
    "crops.height",
    "crops.width",
    "camera_info_policy",
    "camera_info_url",
    "sync.slop_ms",
    "sync.queue_size",
    "topics.image",
    "topics.camera_info",
    "topics.detections",
    "topics.output",
    "qos.input",
    "transport.ros2",
    "transport.iceoryx2",
    "iceoryx2.service",
    "iceoryx2.max_subscribers",
    "iceoryx2.buffer_size",
    "limits.max_rois",
    "limits.max_frame_bytes",
    "limits.max_message_bytes",
    "use_sim_time",
];

fn err(name: &str, message: impl Into<String>) -> ParamError {
    ParamError {
        name: name.to_string(),
        message: message.into(),
    }
}

fn shown(v: &Value) -> String {
    match serde_yaml::to_string(v) {
        Ok(s) => s.trim().to_string(),
        Err(_) => "?".into(),
    }
}

fn boolean(name: &str, v: &Value) -> Result<bool, ParamError> {
    v.as_bool()
        .ok_or_else(|| err(name, format!("must be true or false, got {}", shown(v))))
}

fn int_in(name: &str, v: &Value, lo: u64, hi: u64) -> Result<u64, ParamError> {
    match v.as_u64() {
        Some(n) if (lo..=hi).contains(&n) => Ok(n),
        _ => Err(err(
            name,
            format!("must be an integer in {lo}..={hi}, got {}", shown(v)),
        )),
    }
}

fn number(name: &str, v: &Value) -> Result<f64, ParamError> {
    v.as_f64()
        .filter(|x| x.is_finite())
        .ok_or_else(|| err(name, format!("must be a finite number, got {}", shown(v))))
}

fn text(name: &str, v: &Value) -> Result<String, ParamError> {
    v.as_str()
        .map(str::to_string)
        .ok_or_else(|| err(name, format!("must be a string, got {}", shown(v))))
}

fn choice<T: Copy>(name: &str, v: &Value, options: &[(&str, T)]) -> Result<T, ParamError> {
    let s = v.as_str().unwrap_or_default();
    options
        .iter()
        .find(|(k, _)| *k == s)
        .map(|(_, t)| *t)
        .ok_or_else(|| {
            let names: Vec<&str> = options.iter().map(|(k, _)| *k).collect();
            err(
                name,
                format!("must be one of {}, got {}", names.join(" | "), shown(v)),
            )
        })
}

fn topic(name: &str, v: &Value) -> Result<String, ParamError> {
    let t = text(name, v)?;
    let valid = !t.is_empty()
        && !t.ends_with('/')
        && !t.contains("//")
        && t.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '/' | '~'));
    if valid {
        Ok(t)
    } else {
        Err(err(
            name,
            format!("must be a valid ROS topic name, got {t:?}"),
        ))
    }
}

impl Parameters {
    /// Sets one parameter from a YAML value (what `-p name:=value` and parameter files give).
    pub fn set(&mut self, name: &str, v: &Value) -> Result<(), ParamError> {
        let e = &mut self.encoding;
        match name {
            "mode" => {
                self.mode = choice(
                    name,
                    v,
                    &[
                        ("sparse", Mode::Sparse),
                        ("dense", Mode::Dense),
                        ("both", Mode::Both),
                    ],
                )?
            }
            "encoding" => {
                e.kind = choice(
                    name,
                    v,
                    &[
                        ("kpe", EncodingKind::Kpe),
                        ("image_location", EncodingKind::ImageLocation),
                        ("camconv", EncodingKind::Camconv),
                        ("ray", EncodingKind::Ray),
                    ],
                )?
            }
            "num_frequencies" => e.num_frequencies = int_in(name, v, 1, 16)? as u32,
            "sparse_points" => {
                e.sparse_points = choice(
                    name,
                    v,
                    &[
                        ("center_corners", SparsePoints::CenterCorners),
                        ("center", SparsePoints::Center),
                    ],
                )?
            }
            "dense.height" => e.dense.height = int_in(name, v, 1, 4096)? as u32,
            "dense.width" => e.dense.width = int_in(name, v, 1, 4096)? as u32,
            "dense.align_corners" => e.dense.align_corners = boolean(name, v)?,
            "dense.layout" => {
                e.dense.layout = choice(
                    name,
                    v,
                    &[("chw", DenseLayout::Chw), ("hwc", DenseLayout::Hwc)],
                )?
            }
            "lens" => {
                self.lens = choice(
                    name,
                    v,
                    &[("auto", LensMode::Auto), ("pinhole", LensMode::Pinhole)],
                )?
            }
            "image_is_rectified" => self.image_is_rectified = boolean(name, v)?,
            "clip_boxes" => self.clip_boxes = boolean(name, v)?,
            "camconv.scale" => {
                let s = number(name, v)?;
                if s <= 0.0 {
                    return Err(err(name, format!("must be > 0, got {s}")));
                }
                e.camconv_scale = s;
            }
            "crops.enabled" => self.crops_enabled = boolean(name, v)?,
            "crops.height" => self.crops_height = int_in(name, v, 1, 4096)? as u32,
            "crops.width" => self.crops_width = int_in(name, v, 1, 4096)? as u32,
            "camera_info_policy" => {
                self.camera_info_policy = choice(
                    name,
                    v,
                    &[
                        ("latest", CameraInfoPolicy::Latest),
                        ("exact", CameraInfoPolicy::Exact),
                    ],
                )?
            }
            "camera_info_url" => {
                let url = text(name, v)?;
                if !(url.is_empty() || url.starts_with("file://")) {
                    return Err(err(
                        name,
                        format!("must be empty or a file:// URL, got {url:?}"),
                    ));
                }
                self.camera_info_url = url;
            }
            "sync.slop_ms" => {
                let s = number(name, v)?;
                if s < 0.0 {
                    return Err(err(name, format!("must be >= 0, got {s}")));
                }
                self.sync_slop_ms = s;
            }
            "sync.queue_size" => self.sync_queue_size = int_in(name, v, 1, 1000)? as u32,
            "topics.image" => self.topic_image = topic(name, v)?,
            "topics.camera_info" => self.topic_camera_info = topic(name, v)?,
            "topics.detections" => self.topic_detections = topic(name, v)?,
            "topics.output" => self.topic_output = topic(name, v)?,
            "qos.input" => {
                self.qos_input = choice(
                    name,
                    v,
                    &[
                        ("sensor_data", QosInput::SensorData),
                        ("reliable", QosInput::Reliable),
                    ],
                )?
            }
            "transport.ros2" => self.transport_ros2 = boolean(name, v)?,
            "transport.iceoryx2" => self.transport_iceoryx2 = boolean(name, v)?,
            "iceoryx2.service" => {
                let s = text(name, v)?;
                if s.is_empty() || s.len() > 255 {
                    return Err(err(name, "must be a non-empty name of at most 255 bytes"));
                }
                self.iceoryx2_service = s;
            }
            "iceoryx2.max_subscribers" => {
                self.iceoryx2_max_subscribers = int_in(name, v, 1, 1024)? as u32
            }
            "iceoryx2.buffer_size" => self.iceoryx2_buffer_size = int_in(name, v, 1, 1024)? as u32,
            "limits.max_rois" => self.max_rois = int_in(name, v, 1, 1 << 20)? as u32,
            "limits.max_frame_bytes" => self.max_frame_bytes = int_in(name, v, 1024, 1 << 40)?,
            "limits.max_message_bytes" => self.max_message_bytes = int_in(name, v, 1024, 1 << 40)?,
            "use_sim_time" => self.use_sim_time = boolean(name, v)?,
            _ => return Err(err(name, "no such parameter")),
        }
        Ok(())
    }

    /// Sets a parameter from the text of `-p name:=value`, read as YAML like ROS 2 does.
    pub fn set_from_str(&mut self, name: &str, value: &str) -> Result<(), ParamError> {
        let v: Value =
            serde_yaml::from_str(value).unwrap_or_else(|_| Value::String(value.to_string()));
        self.set(name, &v)
    }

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

    /// The current value of a parameter as YAML, for listings and the parameter services.
    pub fn get(&self, name: &str) -> Option<Value> {
        let e = &self.encoding;
        let s = |x: &str| Value::String(x.to_string());
        let b = Value::Bool;
        let n = |x: u64| Value::Number(x.into());
        Some(match name {
            "mode" => s(match self.mode {
                Mode::Sparse => "sparse",
                Mode::Dense => "dense",
                Mode::Both => "both",
            }),
            "encoding" => s(e.kind.as_str()),
            "num_frequencies" => n(e.num_frequencies.into()),
            "sparse_points" => s(match e.sparse_points {
                SparsePoints::CenterCorners => "center_corners",
                SparsePoints::Center => "center",
            }),
            "dense.height" => n(e.dense.height.into()),
            "dense.width" => n(e.dense.width.into()),
            "dense.align_corners" => b(e.dense.align_corners),
            "dense.layout" => s(e.dense.layout.as_str()),
            "lens" => s(match self.lens {
                LensMode::Auto => "auto",
                LensMode::Pinhole => "pinhole",
            }),
            "image_is_rectified" => b(self.image_is_rectified),
            "clip_boxes" => b(self.clip_boxes),
            "camconv.scale" => Value::Number(e.camconv_scale.into()),
            "crops.enabled" => b(self.crops_enabled),
            "crops.height" => n(self.crops_height.into()),
            "crops.width" => n(self.crops_width.into()),
            "camera_info_policy" => s(match self.camera_info_policy {
                CameraInfoPolicy::Latest => "latest",
                CameraInfoPolicy::Exact => "exact",
            }),
            "camera_info_url" => s(&self.camera_info_url),
            "sync.slop_ms" => Value::Number(self.sync_slop_ms.into()),
            "sync.queue_size" => n(self.sync_queue_size.into()),
            "topics.image" => s(&self.topic_image),
            "topics.camera_info" => s(&self.topic_camera_info),
            "topics.detections" => s(&self.topic_detections),
            "topics.output" => s(&self.topic_output),
            "qos.input" => s(match self.qos_input {
                QosInput::SensorData => "sensor_data",
                QosInput::Reliable => "reliable",
            }),
            "transport.ros2" => b(self.transport_ros2),
            "transport.iceoryx2" => b(self.transport_iceoryx2),
            "iceoryx2.service" => s(&self.iceoryx2_service),
            "iceoryx2.max_subscribers" => n(self.iceoryx2_max_subscribers.into()),
            "iceoryx2.buffer_size" => n(self.iceoryx2_buffer_size.into()),
            "limits.max_rois" => n(self.max_rois.into()),
            "limits.max_frame_bytes" => n(self.max_frame_bytes),
            "limits.max_message_bytes" => n(self.max_message_bytes),
            "use_sim_time" => b(self.use_sim_time),
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_round_trips_through_get_and_set() {
        let mut p = Parameters::default();
        for name in PARAMETER_NAMES {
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
