//! How one parameter's value is checked and converted: the `Kind` column of the parameter
//! table, and `ParamValue`, the conversion between a field and its YAML form (what
//! parameter files, `-p name:=value` and the ROS 2 parameter services carry).

use serde_yaml::Value;

use super::param_types::{OutputHistory, ParamError, QosInput, err};
use crate::encoding::{Aspect, DenseLayout, EncodingKind, Interpolation, Outside, SparsePoints};
use crate::geometry::LensMode;
use crate::pipeline::{CameraInfoPolicy, CropFormat, ImageTransport, Mode};

/// What a parameter accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    Bool,
    /// An integer in `min..=max`.
    Int {
        min: u64,
        max: u64,
    },
    /// A finite number above `min` (or at least `min` with `inclusive`).
    Float {
        min: f64,
        inclusive: bool,
        max: f64,
    },
    /// Three finite numbers, each above `min` (or at least `min` with `inclusive`).
    Triple {
        min: f64,
        inclusive: bool,
    },
    /// One of the names of the field's type ([`Choice::OPTIONS`]).
    Choice,
    Text(TextRule),
}

/// Which strings a text parameter accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TextRule {
    /// A ROS topic name.
    Topic,
    /// Empty, or a `file://` URL.
    FileUrlOrEmpty,
    /// A non-empty iceoryx2 service name of at most 255 bytes.
    ServiceName,
}

impl Kind {
    /// The accepted values as the docs show them; `choices` are the field's names.
    pub fn describe(&self, choices: &[&str]) -> String {
        match *self {
            Kind::Bool => "bool".into(),
            Kind::Int { min, max } => format!("{min}..{max}"),
            Kind::Float { min, max, .. } if max.is_finite() => format!("{min}..{max}"),
            Kind::Float { min, inclusive, .. } => {
                format!("{} {min}", if inclusive { ">=" } else { ">" })
            }
            Kind::Triple { min, .. } if min.is_infinite() => "3 numbers".into(),
            Kind::Triple { min, inclusive } => {
                format!(
                    "3 numbers, each {} {min}",
                    if inclusive { ">=" } else { ">" }
                )
            }
            Kind::Choice => choices.join(" \\| "),
            Kind::Text(TextRule::Topic) => "topic name".into(),
            Kind::Text(TextRule::FileUrlOrEmpty) => "file:// URL or empty".into(),
            Kind::Text(TextRule::ServiceName) => "service name".into(),
        }
    }
}

/// `v` as one line of YAML (lists in flow style), for messages and generated files.
pub(crate) fn shown(v: &Value) -> String {
    if let Value::Sequence(items) = v {
        let items: Vec<String> = items.iter().map(shown).collect();
        return format!("[{}]", items.join(", "));
    }
    match serde_yaml::to_string(v) {
        Ok(s) => s.trim().to_string(),
        Err(_) => "?".into(),
    }
}

/// A field of `Parameters` as a parameter value.
pub trait ParamValue {
    fn to_yaml(&self) -> Value;
    /// Sets the field from `v`, checked against `kind`; the error names `name`.
    fn set_yaml(&mut self, name: &str, kind: &Kind, v: &Value) -> Result<(), ParamError>;
    /// The names a choice accepts (empty for other values).
    fn choices(&self) -> Vec<&'static str> {
        Vec::new()
    }
}

/// The table and a field disagree about the field's type: a bug the table tests catch.
fn wrong_kind(name: &str) -> ParamError {
    err(name, "parameter table: kind does not fit the field")
}

impl ParamValue for bool {
    fn to_yaml(&self) -> Value {
        Value::Bool(*self)
    }
    fn set_yaml(&mut self, name: &str, kind: &Kind, v: &Value) -> Result<(), ParamError> {
        if *kind != Kind::Bool {
            return Err(wrong_kind(name));
        }
        *self = v
            .as_bool()
            .ok_or_else(|| err(name, format!("must be true or false, got {}", shown(v))))?;
        Ok(())
    }
}

fn int_in(name: &str, kind: &Kind, v: &Value) -> Result<u64, ParamError> {
    let Kind::Int { min, max } = *kind else {
        return Err(wrong_kind(name));
    };
    match v.as_u64() {
        Some(n) if (min..=max).contains(&n) => Ok(n),
        _ => Err(err(
            name,
            format!("must be an integer in {min}..={max}, got {}", shown(v)),
        )),
    }
}

impl ParamValue for u32 {
    fn to_yaml(&self) -> Value {
        Value::Number(u64::from(*self).into())
    }
    fn set_yaml(&mut self, name: &str, kind: &Kind, v: &Value) -> Result<(), ParamError> {
        let n = int_in(name, kind, v)?;
        *self = u32::try_from(n).map_err(|_| wrong_kind(name))?;
        Ok(())
    }
}

impl ParamValue for u64 {
    fn to_yaml(&self) -> Value {
        Value::Number((*self).into())
    }
    fn set_yaml(&mut self, name: &str, kind: &Kind, v: &Value) -> Result<(), ParamError> {
        *self = int_in(name, kind, v)?;
        Ok(())
    }
}

impl ParamValue for f64 {
    fn to_yaml(&self) -> Value {
        Value::Number((*self).into())
    }
    fn set_yaml(&mut self, name: &str, kind: &Kind, v: &Value) -> Result<(), ParamError> {
        let Kind::Float {
            min,
            inclusive,
            max,
        } = *kind
        else {
            return Err(wrong_kind(name));
        };
        let x = v
            .as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| err(name, format!("must be a finite number, got {}", shown(v))))?;
        if x > max {
            return Err(err(name, format!("must be in {min}..={max}, got {x}")));
        }
        let ok = if inclusive { x >= min } else { x > min };
        if !ok {
            let op = if inclusive { ">=" } else { ">" };
            return Err(err(name, format!("must be {op} {min}, got {x}")));
        }
        *self = x;
        Ok(())
    }
}

impl ParamValue for [f64; 3] {
    fn to_yaml(&self) -> Value {
        Value::Sequence(self.iter().map(|x| Value::Number((*x).into())).collect())
    }
    fn set_yaml(&mut self, name: &str, kind: &Kind, v: &Value) -> Result<(), ParamError> {
        let Kind::Triple { min, inclusive } = *kind else {
            return Err(wrong_kind(name));
        };
        let bad = || {
            err(
                name,
                format!("must be a list of 3 finite numbers, got {}", shown(v)),
            )
        };
        let items = v.as_sequence().filter(|s| s.len() == 3).ok_or_else(bad)?;
        let mut out = [0.0; 3];
        for (o, item) in out.iter_mut().zip(items) {
            *o = item.as_f64().filter(|x| x.is_finite()).ok_or_else(bad)?;
            if !(if inclusive { *o >= min } else { *o > min }) {
                let op = if inclusive { ">=" } else { ">" };
                return Err(err(name, format!("each value must be {op} {min}, got {o}")));
            }
        }
        *self = out;
        Ok(())
    }
}

fn valid_topic(t: &str) -> bool {
    !t.is_empty()
        && !t.ends_with('/')
        && !t.contains("//")
        && t.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '/' | '~'))
}

impl ParamValue for String {
    fn to_yaml(&self) -> Value {
        Value::String(self.clone())
    }
    fn set_yaml(&mut self, name: &str, kind: &Kind, v: &Value) -> Result<(), ParamError> {
        let Kind::Text(rule) = *kind else {
            return Err(wrong_kind(name));
        };
        let t = v
            .as_str()
            .ok_or_else(|| err(name, format!("must be a string, got {}", shown(v))))?;
        let problem = match rule {
            TextRule::Topic if !valid_topic(t) => {
                Some(format!("must be a valid ROS topic name, got {t:?}"))
            }
            TextRule::FileUrlOrEmpty if !(t.is_empty() || t.starts_with("file://")) => {
                Some(format!("must be empty or a file:// URL, got {t:?}"))
            }
            TextRule::ServiceName if t.is_empty() || t.len() > 255 => {
                Some("must be a non-empty name of at most 255 bytes".into())
            }
            _ => None,
        };
        if let Some(m) = problem {
            return Err(err(name, m));
        }
        *self = t.to_string();
        Ok(())
    }
}

/// An enumeration parameter: each value and its name.
pub trait Choice: Copy + PartialEq + 'static {
    const OPTIONS: &'static [(&'static str, Self)];
}

impl<T: Choice> ParamValue for T {
    fn to_yaml(&self) -> Value {
        let name = T::OPTIONS
            .iter()
            .find(|(_, v)| v == self)
            .map_or("", |(n, _)| *n);
        Value::String(name.to_string())
    }
    fn set_yaml(&mut self, name: &str, kind: &Kind, v: &Value) -> Result<(), ParamError> {
        if *kind != Kind::Choice {
            return Err(wrong_kind(name));
        }
        let s = v.as_str().unwrap_or_default();
        let found = T::OPTIONS.iter().find(|(k, _)| *k == s);
        let Some((_, value)) = found else {
            return Err(err(
                name,
                format!(
                    "must be one of {}, got {}",
                    self.choices().join(" | "),
                    shown(v)
                ),
            ));
        };
        *self = *value;
        Ok(())
    }
    fn choices(&self) -> Vec<&'static str> {
        T::OPTIONS.iter().map(|(n, _)| *n).collect()
    }
}

impl Choice for Mode {
    const OPTIONS: &'static [(&'static str, Self)] = &[
        ("sparse", Mode::Sparse),
        ("dense", Mode::Dense),
        ("both", Mode::Both),
    ];
}

impl Choice for EncodingKind {
    const OPTIONS: &'static [(&'static str, Self)] = &[
        ("kpe", EncodingKind::Kpe),
        ("image_location", EncodingKind::ImageLocation),
        ("camconv", EncodingKind::Camconv),
        ("ray", EncodingKind::Ray),
    ];
}

impl Choice for SparsePoints {
    const OPTIONS: &'static [(&'static str, Self)] = &[
        ("center_corners", SparsePoints::CenterCorners),
        ("center", SparsePoints::Center),
    ];
}

impl Choice for DenseLayout {
    const OPTIONS: &'static [(&'static str, Self)] =
        &[("chw", DenseLayout::Chw), ("hwc", DenseLayout::Hwc)];
}

impl Choice for LensMode {
    const OPTIONS: &'static [(&'static str, Self)] =
        &[("auto", LensMode::Auto), ("pinhole", LensMode::Pinhole)];
}

impl Choice for CameraInfoPolicy {
    const OPTIONS: &'static [(&'static str, Self)] = &[
        ("latest", CameraInfoPolicy::Latest),
        ("exact", CameraInfoPolicy::Exact),
    ];
}

impl Choice for ImageTransport {
    const OPTIONS: &'static [(&'static str, Self)] = &[
        ("raw", ImageTransport::Raw),
        ("compressed", ImageTransport::Compressed),
    ];
}

impl Choice for QosInput {
    const OPTIONS: &'static [(&'static str, Self)] = &[
        ("sensor_data", QosInput::SensorData),
        ("reliable", QosInput::Reliable),
    ];
}

impl Choice for OutputHistory {
    const OPTIONS: &'static [(&'static str, Self)] = &[
        ("keep_last", OutputHistory::KeepLast),
        ("keep_all", OutputHistory::KeepAll),
    ];
}

impl Choice for Aspect {
    const OPTIONS: &'static [(&'static str, Self)] = &[
        ("stretch", Aspect::Stretch),
        ("square", Aspect::Square),
        ("grid", Aspect::Grid),
    ];
}

impl Choice for Interpolation {
    const OPTIONS: &'static [(&'static str, Self)] = &[
        ("bilinear", Interpolation::Bilinear),
        ("bicubic", Interpolation::Bicubic),
        ("area", Interpolation::Area),
    ];
}

impl Choice for CropFormat {
    const OPTIONS: &'static [(&'static str, Self)] =
        &[("image", CropFormat::Image), ("tensor", CropFormat::Tensor)];
}

impl Choice for Outside {
    const OPTIONS: &'static [(&'static str, Self)] = &[
        ("clip", Outside::Clip),
        ("keep", Outside::Keep),
        ("paper", Outside::Paper),
    ];
}
