//! `kpe_node` for Python: the node's own encoder, for training code. A camera and an encoder
//! are made from the node's inputs and parameter names, with the node's checks and messages;
//! `encode` and `crops` run the very pipeline the node runs (`kpe_node::pipeline::Pipeline`)
//! on one frame, into arrays handed to numpy without a copy, with the GIL released.

mod camera;
#[cfg(feature = "compressed")]
mod decode;
mod encoder;
mod frame;
#[cfg(feature = "replay")]
mod replay;
mod values;

use pyo3::prelude::*;

#[pymodule]
fn _kpe_node(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<camera::Camera>()?;
    m.add_class::<encoder::Encoder>()?;
    #[cfg(feature = "compressed")]
    m.add_function(wrap_pyfunction!(decode::decode_image, m)?)?;
    #[cfg(feature = "replay")]
    {
        m.add_function(wrap_pyfunction!(replay::replay, m)?)?;
        m.add_function(wrap_pyfunction!(replay::read_encodings, m)?)?;
    }
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
