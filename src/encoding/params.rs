//! What to encode: kind, frequencies, points, dense grid. Checked once, used per ROI.

use thiserror::Error;

use super::simd::Isa;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EncodingKind {
    /// Sinusoids of the viewing angles (the paper's method).
    #[default]
    Kpe,
    /// The same sinusoids over normalised image coordinates.
    ImageLocation,
    /// Cam-Conv channels (dense only).
    Camconv,
    /// The unit viewing ray, 3 values per point.
    Ray,
}

impl EncodingKind {
    pub fn as_str(self) -> &'static str {
        match self {
            EncodingKind::Kpe => "kpe",
            EncodingKind::ImageLocation => "image_location",
            EncodingKind::Camconv => "camconv",
            EncodingKind::Ray => "ray",
        }
    }
    /// The code used in the shared-memory frame header.
    pub fn code(self) -> u32 {
        self as u32
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SparsePoints {
    #[default]
    CenterCorners,
    Center,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DenseLayout {
    #[default]
    Chw,
    Hwc,
}

impl DenseLayout {
    pub fn as_str(self) -> &'static str {
        match self {
            DenseLayout::Chw => "chw",
            DenseLayout::Hwc => "hwc",
        }
    }
}

/// The dense sampling grid over a box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DenseShape {
    pub height: u32,
    pub width: u32,
    pub align_corners: bool,
    pub layout: DenseLayout,
}

impl Default for DenseShape {
    fn default() -> Self {
        Self {
            height: 7,
            width: 7,
            align_corners: false,
            layout: DenseLayout::Chw,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ParamsError {
    #[error("num_frequencies must be in 1..=16, got {0}")]
    Frequencies(u32),
    #[error("dense grid must be 1..=4096 on each side, got {0}x{1}")]
    DenseSize(u32, u32),
}

/// The encoding options of SPEC §3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncodingParams {
    pub kind: EncodingKind,
    pub num_frequencies: u32,
    pub sparse_points: SparsePoints,
    pub dense: DenseShape,
    pub camconv_scale: f64,
    /// The instruction set the encoders run with (`Isa::best` unless a test says otherwise).
    pub isa: Isa,
}

impl Default for EncodingParams {
    fn default() -> Self {
        Self {
            kind: EncodingKind::Kpe,
            num_frequencies: 4,
            sparse_points: SparsePoints::CenterCorners,
            dense: DenseShape::default(),
            camconv_scale: 320.0,
            isa: Isa::best(),
        }
    }
}

impl EncodingParams {
    pub fn validate(&self) -> Result<(), ParamsError> {
        if !(1..=16).contains(&self.num_frequencies) {
            return Err(ParamsError::Frequencies(self.num_frequencies));
        }
        let d = &self.dense;
        if !(1..=4096).contains(&d.height) || !(1..=4096).contains(&d.width) {
            return Err(ParamsError::DenseSize(d.height, d.width));
        }
        Ok(())
    }

    fn points(&self) -> usize {
        match self.sparse_points {
            SparsePoints::CenterCorners => 5,
            SparsePoints::Center => 1,
        }
    }

    /// f32 values per ROI of the sparse encoding (0 for camconv, which is dense-only).
    pub fn sparse_len(&self) -> usize {
        let l = self.num_frequencies as usize;
        match self.kind {
            EncodingKind::Kpe | EncodingKind::ImageLocation => self.points() * 4 * l,
            EncodingKind::Ray => self.points() * 3,
            EncodingKind::Camconv => 0,
        }
    }

    /// Channels of the dense encoding.
    pub fn dense_channels(&self) -> usize {
        match self.kind {
            EncodingKind::Kpe | EncodingKind::ImageLocation => 4 * self.num_frequencies as usize,
            EncodingKind::Camconv => 6,
            EncodingKind::Ray => 3,
        }
    }

    /// f32 values per ROI of the dense encoding.
    pub fn dense_len(&self) -> usize {
        self.dense_channels() * self.dense.height as usize * self.dense.width as usize
    }
}
