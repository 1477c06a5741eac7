//! What an encoder reports besides its values: a buffer of the wrong size, and what it
//! noticed while filling one. A leaf every encoder imports.

use thiserror::Error;

/// A caller passed a buffer of the wrong size.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("output buffer holds {got} values, the encoding needs {expected}")]
pub struct OutputLenError {
    pub expected: usize,
    pub got: usize,
}

/// What an encoder noticed while filling its buffer.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EncodeStats {
    /// Points beyond the distortion model's fold, encoded at the edge of the modelled field.
    pub points_beyond_fold: u32,
}

impl EncodeStats {
    pub fn add(&mut self, other: EncodeStats) {
        self.points_beyond_fold += other.points_beyond_fold;
    }
}

pub(crate) fn check_len(out: &[f32], expected: usize) -> Result<(), OutputLenError> {
    if out.len() == expected {
        Ok(())
    } else {
        Err(OutputLenError {
            expected,
            got: out.len(),
        })
    }
}
