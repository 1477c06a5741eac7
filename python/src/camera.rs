//! `Camera`: a CameraInfo, made from a CameraInfo-like dict, a calibration YAML (as
//! `camera_info_url` reads it) or K, D, model and size, and checked as the node checks one.

use std::path::PathBuf;

use kpe_node::config::load_calibration;
use kpe_node::geometry::{CameraModel, LensMode};
use kpe_node::msgs::sensor_msgs::{CameraInfo, RegionOfInterest};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

#[pyclass(module = "kpe_node", frozen)]
#[derive(Debug, Clone)]
pub struct Camera {
    pub(crate) info: CameraInfo,
}

/// The node's checks of a calibration (SPEC section 1), as a `ValueError`.
fn checked(info: CameraInfo) -> PyResult<Camera> {
    CameraModel::new(&info, LensMode::Auto, false)
        .map_err(|e| PyValueError::new_err(format!("bad calibration: {e}")))?;
    Ok(Camera { info })
}

fn array<const N: usize>(name: &str, v: Vec<f64>) -> PyResult<[f64; N]> {
    let got = v.len();
    v.try_into()
        .map_err(|_| PyValueError::new_err(format!("{name} needs {N} numbers, got {got}")))
}

fn get<'py, T: FromPyObjectOwned<'py>>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<T>> {
    match d.get_item(key)? {
        Some(v) => match v.extract::<T>() {
            Ok(x) => Ok(Some(x)),
            Err(e) => {
                let e: PyErr = e.into();
                Err(PyValueError::new_err(format!("camera info '{key}': {e}")))
            }
        },
        None => Ok(None),
    }
}

#[pymethods]
impl Camera {
    /// A camera from K (9 numbers, row major), D, the distortion model and the image size.
    #[new]
    #[pyo3(signature = (k, d, distortion_model, width, height))]
    fn new(
        k: Vec<f64>,
        d: Vec<f64>,
        distortion_model: String,
        width: u32,
        height: u32,
    ) -> PyResult<Self> {
        let k = array::<9>("K", k)?;
        let mut p = [0.0; 12];
        (p[0], p[2], p[5], p[6], p[10]) = (k[0], k[2], k[4], k[5], 1.0);
        checked(CameraInfo {
            width,
            height,
            distortion_model,
            d,
            k,
            p,
            ..CameraInfo::default()
        })
    }

    /// A camera from a dict with CameraInfo's fields: `width`, `height`, `k` (required) and
    /// `distortion_model`, `d`, `r`, `p`, `binning_x`, `binning_y`, `roi` (a dict of
    /// `x_offset`, `y_offset`, `width`, `height`, `do_rectify`). Upper-case `K`, `D`, `R`, `P`
    /// are accepted too.
    #[staticmethod]
    fn from_camera_info(info: &Bound<'_, PyDict>) -> PyResult<Self> {
        let either = |a: &str, b: &str| -> PyResult<Option<Vec<f64>>> {
            Ok(get::<Vec<f64>>(info, a)?.or(get::<Vec<f64>>(info, b)?))
        };
        let required = |key: &str| PyKeyError::new_err(format!("camera info needs '{key}'"));
        let mut c = CameraInfo {
            width: get(info, "width")?.ok_or_else(|| required("width"))?,
            height: get(info, "height")?.ok_or_else(|| required("height"))?,
            k: array::<9>("K", either("k", "K")?.ok_or_else(|| required("k"))?)?,
            distortion_model: get(info, "distortion_model")?.unwrap_or_default(),
            d: either("d", "D")?.unwrap_or_default(),
            binning_x: get(info, "binning_x")?.unwrap_or(0),
            binning_y: get(info, "binning_y")?.unwrap_or(0),
            ..CameraInfo::default()
        };
        if let Some(r) = either("r", "R")? {
            c.r = array::<9>("R", r)?;
        }
        if let Some(p) = either("p", "P")? {
            c.p = array::<12>("P", p)?;
        }
        if let Some(roi) = get::<Bound<'_, PyDict>>(info, "roi")? {
            c.roi = RegionOfInterest {
                x_offset: get(&roi, "x_offset")?.unwrap_or(0),
                y_offset: get(&roi, "y_offset")?.unwrap_or(0),
                width: get(&roi, "width")?.unwrap_or(0),
                height: get(&roi, "height")?.unwrap_or(0),
                do_rectify: get(&roi, "do_rectify")?.unwrap_or(false),
            };
        }
        checked(c)
    }

    /// A camera from a calibration YAML file, as the node's `camera_info_url` reads it.
    #[staticmethod]
    fn from_yaml(path: PathBuf) -> PyResult<Self> {
        let info = load_calibration(&path).map_err(|e| PyValueError::new_err(e.to_string()))?;
        checked(info)
    }

    #[getter]
    fn width(&self) -> u32 {
        self.info.width
    }

    #[getter]
    fn height(&self) -> u32 {
        self.info.height
    }

    #[getter]
    fn distortion_model(&self) -> &str {
        &self.info.distortion_model
    }

    fn __repr__(&self) -> String {
        format!(
            "Camera({}x{}, {:?}, fx={}, fy={})",
            self.info.width,
            self.info.height,
            self.info.distortion_model,
            self.info.k[0],
            self.info.k[4]
        )
    }
}
