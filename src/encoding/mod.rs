//! The encodings of SPEC §3: sparse and dense KPE and the paper's baselines.
//!
//! Every encoder writes into a caller-provided `&mut [f32]`, so one code path fills a `Vec`,
//! a ROS message field or an iceoryx2 shared-memory loan. Values are computed in f64 and
//! rounded once to f32.

mod crop;
mod dense;
mod fast_atan;
mod kernels;
mod outcome;
mod params;
mod region;
pub mod second_core;
pub mod simd;
mod sinusoids;
mod sparse;
mod tensor;

pub use crop::{Border, CropError, CropScratch, CropSource, Interpolation, PixelFormat};
pub use dense::{DenseEncoder, sample as grid_sample};
pub use fast_atan::atan2 as fast_atan2;
pub use params::{
    DenseLayout, DenseShape, EncodingKind, EncodingParams, ParamsError, SparsePoints,
};
pub use region::{Aspect, Outside, Region, RegionPolicy};
pub use simd::Isa;
pub use sinusoids::{SinCos, ladder};
pub use sparse::{encode_sparse, encode_sparse_batch};
pub use tensor::{TensorNorm, TensorWriter, tensor_channels, tensor_code};

pub use outcome::{EncodeStats, OutputLenError};
