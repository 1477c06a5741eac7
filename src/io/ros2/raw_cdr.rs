//! `RawCdr`: a message whose CDR body is already written (by `EncodedFrame::write_cdr`), so
//! the publisher sends those bytes as they are instead of re-serialising a struct.

use serde::ser::{Serialize, SerializeTuple, Serializer};

/// CDR bytes without the 4-byte encapsulation header (the DDS writer adds its own).
#[derive(Debug, Clone, Default)]
pub struct RawCdr(pub Vec<u8>);

impl RawCdr {
    /// The body of a buffer that starts with the encapsulation header. ros2-client's
    /// `publish` takes the message by value, so this one copy is the ROS path's only one.
    pub fn from_encapsulated(buf: &[u8]) -> Self {
        Self(buf.get(4..).unwrap_or(&[]).to_vec())
    }
}

impl Serialize for RawCdr {
    // A CDR tuple is its elements back to back, and a u8 needs no alignment, so the bytes
    // come out unchanged. (CDR alignment is relative to the body start, where ours began.)
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(self.0.len())?;
        for b in &self.0 {
            t.serialize_element(b)?;
        }
        t.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs;
    use crate::msgs::kpe_msgs::RoiEncodingArray;

    #[test]
    fn raw_bytes_serialise_to_themselves() {
        let m = RoiEncodingArray {
            fx: 1.5,
            distortion_model: "plumb_bob".into(),
            num_frequencies: 3,
            ..RoiEncodingArray::default()
        };
        let full = msgs::encode(&m).expect("encode");
        let raw = RawCdr::from_encapsulated(&full);
        let again = msgs::encode(&raw).expect("encode raw");
        assert_eq!(again, full);
    }
}
