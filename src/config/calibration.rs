//! Calibration files in the ROS `camera_calibration_parsers` YAML format.

use std::path::Path;

use serde::Deserialize;
use thiserror::Error;

use crate::msgs::sensor_msgs::{CameraInfo, RegionOfInterest};

#[derive(Debug, Error)]
pub enum CalibrationFileError {
    #[error("cannot read calibration {path}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("calibration {path} is not a camera_calibration_parsers YAML: {message}")]
    Format { path: String, message: String },
    #[error(
        "calibration {path}: {field} must be {rows}x{cols} with {expected} values, got {got_rows}x{got_cols} with {got}"
    )]
    Matrix {
        path: String,
        field: &'static str,
        rows: usize,
        cols: usize,
        expected: usize,
        got_rows: usize,
        got_cols: usize,
        got: usize,
    },
}

#[derive(Debug, Deserialize)]
struct Matrix {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

#[derive(Debug, Deserialize)]
struct CalibrationYaml {
    image_width: u32,
    image_height: u32,
    #[serde(default)]
    #[allow(dead_code)]
    camera_name: String,
    camera_matrix: Matrix,
    #[serde(default)]
    distortion_model: String,
    distortion_coefficients: Option<Matrix>,
    rectification_matrix: Option<Matrix>,
    projection_matrix: Option<Matrix>,
    #[serde(default)]
    binning_x: u32,
    #[serde(default)]
    binning_y: u32,
}

/// Reads a calibration file into a CameraInfo (header empty).
pub fn load_calibration(path: &Path) -> Result<CameraInfo, CalibrationFileError> {
    let text = super::read_text_file(path).map_err(|source| CalibrationFileError::Read {
        path: path.display().to_string(),
        source,
    })?;
    parse_calibration(&text, &path.display().to_string())
}

pub fn parse_calibration(text: &str, path: &str) -> Result<CameraInfo, CalibrationFileError> {
    let y: CalibrationYaml =
        serde_yaml::from_str(text).map_err(|e| CalibrationFileError::Format {
            path: path.to_string(),
            message: e.to_string(),
        })?;
    let fixed = |field: &'static str,
                 m: &Matrix,
                 rows: usize,
                 cols: usize|
     -> Result<Vec<f64>, CalibrationFileError> {
        if m.rows == rows && m.cols == cols && m.data.len() == rows * cols {
            Ok(m.data.clone())
        } else {
            Err(CalibrationFileError::Matrix {
                path: path.to_string(),
                field,
                rows,
                cols,
                expected: rows * cols,
                got_rows: m.rows,
                got_cols: m.cols,
                got: m.data.len(),
            })
        }
    };
    let mut info = CameraInfo {
        width: y.image_width,
        height: y.image_height,
        distortion_model: y.distortion_model.clone(),
        binning_x: y.binning_x,
        binning_y: y.binning_y,
        roi: RegionOfInterest::default(),
        ..CameraInfo::default()
    };
    let k = fixed("camera_matrix", &y.camera_matrix, 3, 3)?;
    info.k.copy_from_slice(&k);
    if let Some(d) = &y.distortion_coefficients {
        let n = d.data.len();
        info.d = fixed("distortion_coefficients", d, 1, n)?;
    }
    if let Some(r) = &y.rectification_matrix {
        info.r
            .copy_from_slice(&fixed("rectification_matrix", r, 3, 3)?);
    }
    match &y.projection_matrix {
        Some(p) => info
            .p
            .copy_from_slice(&fixed("projection_matrix", p, 3, 4)?),
        None => {
            // As camera_info_manager does: P = [K | 0].
            for r in 0..3 {
                for c in 0..3 {
                    info.p[r * 4 + c] = info.k[r * 3 + c];
                }
            }
        }
    }
    Ok(info)
}

#[cfg(test)]
mod tests {
    use super::*;

    const KITTI: &str = "image_width: 1242\nimage_height: 375\ncamera_name: kitti\n\
        camera_matrix:\n  rows: 3\n  cols: 3\n  data: [721.5377, 0, 609.5593, 0, 721.5377, 172.854, 0, 0, 1]\n\
        distortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0, 0, 0, 0, 0]\n\
        rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n\
        projection_matrix:\n  rows: 3\n  cols: 4\n  data: [721.5377, 0, 609.5593, 0, 0, 721.5377, 172.854, 0, 0, 0, 1, 0]\n";

    #[test]
    fn parses_the_ros_format() {
        let info = parse_calibration(KITTI, "k.yaml").unwrap();
        assert_eq!((info.width, info.height), (1242, 375));
        assert_eq!(info.k[2], 609.5593);
        assert_eq!(info.d.len(), 5);
        assert_eq!(info.p[5], 721.5377);
    }

    #[test]
    fn wrong_shapes_are_errors() {
        let bad = KITTI.replace("cols: 4", "cols: 5");
        let e = parse_calibration(&bad, "k.yaml").unwrap_err();
        assert!(e.to_string().contains("projection_matrix"), "{e}");
        assert!(parse_calibration("image_width: x", "k.yaml").is_err());
        assert!(parse_calibration("", "k.yaml").is_err());
    }
}
