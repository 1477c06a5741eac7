//! `Encoder`: the node's parameters (its names, ranges and messages) and the calls that
//! encode one frame's boxes, returning numpy arrays.

use std::path::PathBuf;

use kpe_node::config::{NODE_NAME, Parameters, load_params_file};
use kpe_node::msgs::sensor_msgs::Image;
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArrayMethods, PyReadonlyArray2, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::camera::Camera;
use crate::frame::{self, BoxFormat, FrameOut};
use crate::values::to_yaml;

#[pyclass(module = "kpe_node", frozen)]
pub struct Encoder {
    params: Parameters,
}

pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The boxes of an `(N, 4)` float64 array, each finite.
fn boxes_of(boxes: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[f64; 4]>> {
    let a = boxes.as_array();
    if a.ncols() != 4 {
        return Err(value_error(format!(
            "boxes must have shape (N, 4), got {:?}",
            a.shape()
        )));
    }
    let mut out = Vec::with_capacity(a.nrows());
    for (i, row) in a.rows().into_iter().enumerate() {
        let b = [row[0], row[1], row[2], row[3]];
        if !b.iter().all(|v| v.is_finite()) {
            return Err(value_error(format!("boxes row {i} is not finite: {b:?}")));
        }
        out.push(b);
    }
    Ok(out)
}

fn box_format(name: &str) -> PyResult<BoxFormat> {
    match name {
        "xyxy" => Ok(BoxFormat::Xyxy),
        "cxcywh" => Ok(BoxFormat::Cxcywh),
        other => Err(value_error(format!(
            "box_format {other:?} is not xyxy or cxcywh"
        ))),
    }
}

/// An `(H, W)` or `(H, W, C)` uint8 / uint16 array as the Image the node would receive.
fn image_of(image: &Bound<'_, PyUntypedArray>, encoding: Option<&str>) -> PyResult<Image> {
    let shape = image.shape().to_vec();
    let (h, w, c) = match shape[..] {
        [h, w] => (h, w, 1),
        [h, w, c] => (h, w, c),
        _ => {
            return Err(value_error(format!(
                "image must be (H, W) or (H, W, C), got shape {shape:?}"
            )));
        }
    };
    if h == 0 || w == 0 {
        return Err(value_error(format!("image is empty ({w} x {h})")));
    }
    let (data, bytes_per_channel) =
        // A C-contiguous array (what cv2, PIL and torch hand over) is one memcpy; ndarray's
        // element iterator, the general case, made a 1080p rgb8 frame cost 15 ms.
        if let Ok(a) = image.extract::<numpy::PyReadonlyArrayDyn<'_, u8>>() {
            let data = match a.as_slice() {
                Ok(s) => s.to_vec(),
                Err(_) => a.as_array().iter().copied().collect(),
            };
            (data, 1)
        } else if let Ok(a) = image.extract::<numpy::PyReadonlyArrayDyn<'_, u16>>() {
            let data = match a.as_slice() {
                Ok(s) => s.iter().flat_map(|v| v.to_le_bytes()).collect(),
                Err(_) => a.as_array().iter().flat_map(|v| v.to_le_bytes()).collect(),
            };
            (data, 2)
        } else {
            return Err(value_error(format!(
                "image dtype must be uint8 or uint16, got {}",
                image.dtype()
            )));
        };
    let default = match (c, bytes_per_channel) {
        (1, 1) => "mono8",
        (1, 2) => "mono16",
        (3, 1) => "rgb8",
        (4, 1) => "rgba8",
        _ => {
            return Err(value_error(format!(
                "no image encoding has {c} channels of {} bytes",
                bytes_per_channel
            )));
        }
    };
    let too_big = || value_error("image too large");
    Ok(Image {
        height: u32::try_from(h).map_err(|_| too_big())?,
        width: u32::try_from(w).map_err(|_| too_big())?,
        encoding: encoding.unwrap_or(default).to_string(),
        is_bigendian: 0,
        step: u32::try_from(w * c * bytes_per_channel).map_err(|_| too_big())?,
        data,
        ..Image::default()
    })
}

/// A flat vector as a numpy array of `shape`, without a copy.
pub(crate) fn shaped<'py, T: numpy::Element>(
    py: Python<'py>,
    v: Vec<T>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let a = Array1::from_vec(v).into_pyarray(py);
    Ok(a.reshape(shape)?.into_any())
}

fn to_dict<'py>(py: Python<'py>, f: FrameOut) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = f.rois;
    d.set_item("index", shaped(py, f.index, &[n])?)?;
    d.set_item("regions", shaped(py, f.regions, &[n, 4])?)?;
    d.set_item("clipped", shaped(py, f.clipped, &[n])?)?;
    d.set_item("beyond_image", shaped(py, f.beyond_image, &[n])?)?;
    d.set_item("angles", shaped(py, f.angles, &[n, 10])?)?;
    d.set_item("sparse", shaped(py, f.sparse, &[n, f.sparse_len])?)?;
    let [c, h, w] = f.dense_shape;
    let dense_shape = if f.dense_hwc {
        [n, h, w, c]
    } else {
        [n, c, h, w]
    };
    d.set_item("dense", shaped(py, f.dense, &dense_shape)?)?;
    let [ch, cw, cc] = f.crop_shape;
    // With `crops.format: tensor` the crops are the tensors; the byte crops are empty.
    let crop_shape = match f.crops.len() == n * ch * cw * cc * f.crop_bytes_per_channel {
        true => [n, ch, cw, cc],
        false => [n, 0, 0, 0],
    };
    if f.crop_bytes_per_channel == 2 {
        let big = f.crop_big_endian;
        let px: Vec<u16> = f
            .crops
            .chunks_exact(2)
            .map(|b| {
                if big {
                    u16::from_be_bytes([b[0], b[1]])
                } else {
                    u16::from_le_bytes([b[0], b[1]])
                }
            })
            .collect();
        d.set_item("crops", shaped(py, px, &crop_shape)?)?;
    } else {
        d.set_item("crops", shaped(py, f.crops, &crop_shape)?)?;
    }
    d.set_item(
        "tensors",
        shaped(py, f.tensors, &[n, f.tensor_channels, ch, cw])?,
    )?;
    d.set_item("points_beyond_fold", f.points_beyond_fold)?;
    d.set_item("boxes_dropped", f.boxes_dropped)?;
    Ok(d)
}

/// `base`, then a parameter file, then a dict of parameter names, checked as the node checks.
pub(crate) fn parameters(
    mut p: Parameters,
    params: Option<&Bound<'_, PyDict>>,
    params_file: Option<PathBuf>,
) -> PyResult<Parameters> {
    if let Some(path) = params_file {
        load_params_file(&path, NODE_NAME, "", &mut p).map_err(value_error)?;
    }
    if let Some(d) = params {
        for (k, v) in d.iter() {
            let name: String = k.extract()?;
            p.set(&name, &to_yaml(&name, &v)?).map_err(value_error)?;
        }
    }
    p.validate().map_err(value_error)?;
    Ok(p)
}

#[pymethods]
impl Encoder {
    /// An encoder from the node's parameters: a dict of parameter names (`mode`,
    /// `dense.height`, `crops.enabled`, ...) and/or a ROS 2 parameter file, over the node's
    /// defaults; checked with the node's rules and messages.
    #[new]
    #[pyo3(signature = (params=None, params_file=None))]
    fn new(params: Option<&Bound<'_, PyDict>>, params_file: Option<PathBuf>) -> PyResult<Self> {
        let params = parameters(Parameters::default(), params, params_file)?;
        Ok(Self { params })
    }

    /// The value of one parameter, as the node would list it (YAML text).
    fn parameter(&self, name: &str) -> PyResult<String> {
        let v = self
            .params
            .get(name)
            .ok_or_else(|| value_error(format!("parameter '{name}': no such parameter")))?;
        serde_yaml::to_string(&v)
            .map(|s| s.trim().to_string())
            .map_err(value_error)
    }

    /// The encodings of `boxes` (an `(N, 4)` float64 array, `xyxy` or `cxcywh`) seen by
    /// `camera`: a dict of numpy arrays, one row per encoded box.
    #[pyo3(signature = (camera, boxes, box_format="xyxy"))]
    fn encode<'py>(
        &self,
        py: Python<'py>,
        camera: &Camera,
        boxes: PyReadonlyArray2<'py, f64>,
        box_format: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let format = self::box_format(box_format)?;
        let boxes = boxes_of(&boxes)?;
        if self.params.crops_enabled {
            return Err(value_error(
                "crops.enabled is set: call crops(camera, image, boxes)",
            ));
        }
        let (params, info) = (&self.params, &camera.info);
        let out = py.detach(|| frame::run(params, info, &boxes, format, None));
        to_dict(py, out.map_err(value_error)?)
    }

    /// The viewing angles of the dense grid's sample points over each encoded box's region,
    /// through the lens, in the shape the paper's loaders build theirs: `(N, 2, W, H)`,
    /// `theta_x` first, `x` the first grid axis (numpy's `meshgrid(..., indexing='ij')`). With
    /// `pad_to=R` they are padded top-left into `(N, 2, R, R)` with a `(N, R, R)` mask of the
    /// valid samples. `dense.width`, `dense.height` and `dense.align_corners` set the grid.
    #[pyo3(signature = (camera, boxes, box_format="xyxy", pad_to=None))]
    fn dense_angles<'py>(
        &self,
        py: Python<'py>,
        camera: &Camera,
        boxes: PyReadonlyArray2<'py, f64>,
        box_format: &str,
        pad_to: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let format = self::box_format(box_format)?;
        let boxes = boxes_of(&boxes)?;
        let mut params = self.params.clone();
        (params.crops_enabled, params.mode) = (false, kpe_node::config::Mode::Sparse);
        let (info, d) = (&camera.info, params.encoding.dense);
        let (w, h) = (d.width as usize, d.height as usize);
        let r = pad_to.unwrap_or(0);
        if pad_to.is_some() && (r < w || r < h) {
            return Err(value_error(format!(
                "pad_to {r} is smaller than the {w} x {h} grid"
            )));
        }
        let run = || -> Result<(FrameOut, Vec<f32>), String> {
            let out = frame::run(&params, info, &boxes, format, None)?;
            let model =
                kpe_node::geometry::CameraModel::new(info, params.lens, params.image_is_rectified)
                    .map_err(|e| e.to_string())?;
            let mut angles = Vec::with_capacity(out.rois * 2 * w * h);
            for b in out.regions.chunks_exact(4) {
                for axis in 0..2 {
                    for i in 0..w {
                        let u = kpe_node::encoding::grid_sample(
                            b[0],
                            b[2],
                            d.width,
                            i as u32,
                            d.align_corners,
                        );
                        for j in 0..h {
                            let v = kpe_node::encoding::grid_sample(
                                b[1],
                                b[3],
                                d.height,
                                j as u32,
                                d.align_corners,
                            );
                            let (tx, ty) = model.ray(u, v).angles();
                            angles.push(if axis == 0 { tx } else { ty } as f32);
                        }
                    }
                }
            }
            Ok((out, angles))
        };
        let (out, angles) = py.detach(run).map_err(value_error)?;
        let n = out.rois;
        let dict = PyDict::new(py);
        dict.set_item("index", shaped(py, out.index, &[n])?)?;
        dict.set_item("regions", shaped(py, out.regions, &[n, 4])?)?;
        if pad_to.is_none() {
            dict.set_item("angles", shaped(py, angles, &[n, 2, w, h])?)?;
            return Ok(dict);
        }
        let mut padded = vec![0.0f32; n * 2 * r * r];
        let mut mask = vec![false; n * r * r];
        for (k, src) in angles.chunks_exact(w * h).enumerate() {
            for (i, row) in src.chunks_exact(h).enumerate() {
                let at = k * r * r + i * r;
                padded[at..at + h].copy_from_slice(row);
            }
        }
        for m in mask.chunks_exact_mut(r * r) {
            for i in 0..w {
                m[i * r..i * r + h].fill(true);
            }
        }
        dict.set_item("angles", shaped(py, padded, &[n, 2, r, r])?)?;
        dict.set_item("mask", shaped(py, mask, &[n, r, r])?)?;
        Ok(dict)
    }

    /// As `encode`, with crops of `image` (an `(H, W[, C])` uint8 or uint16 array; its ROS
    /// encoding is `encoding`, by default mono8, mono16, rgb8 or rgba8 from its shape):
    /// `crops` holds the crops (`crops.format: image`), `tensors` the float32 tensors
    /// (`crops.format: tensor`). Needs `crops.enabled`.
    #[pyo3(signature = (camera, image, boxes, box_format="xyxy", encoding=None))]
    fn crops<'py>(
        &self,
        py: Python<'py>,
        camera: &Camera,
        image: &Bound<'py, PyUntypedArray>,
        boxes: PyReadonlyArray2<'py, f64>,
        box_format: &str,
        encoding: Option<&str>,
    ) -> PyResult<Bound<'py, PyDict>> {
        if !self.params.crops_enabled {
            return Err(value_error("crops need crops.enabled: true"));
        }
        let format = self::box_format(box_format)?;
        let boxes = boxes_of(&boxes)?;
        let image = image_of(image, encoding)?;
        let (params, info) = (&self.params, &camera.info);
        let out = py.detach(move || frame::run(params, info, &boxes, format, Some(image)));
        to_dict(py, out.map_err(value_error)?)
    }
}
