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
    // Little-endian u64 words, then the last bytes one by one: the same bytes as a tuple of
    // u8, in an eighth of the serializer calls (with one call a byte, serialising 1.7 MB
    // replies took 26 % of the node's time under load). Valid because the body is the
    // serializer's whole stream, so each word falls on a multiple of 8 (no padding), and
    // the serializer is little-endian, as the body's own encapsulation header says (RustDDS's
    // CDR adapter and `msgs::encode` both are). serde has no call for raw bytes: CDR's
    // `serialize_bytes` writes a length first.
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let words = self.0.chunks_exact(8);
        let tail = words.remainder();
        let mut t = s.serialize_tuple(words.len() + tail.len())?;
        for w in words {
            let mut word = [0u8; 8];
            word.copy_from_slice(w);
            t.serialize_element(&u64::from_le_bytes(word))?;
        }
        for b in tail {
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

    #[test]
    fn any_bytes_come_out_unchanged_through_the_dds_writers_adapter() {
        use ros2_client::dds::rustdds::{CDRSerializerAdapter, no_key::SerializerAdapter};
        // Every length around the word size, bytes that differ in each position.
        for len in 0..40usize {
            let body: Vec<u8> = (0..len).map(|i| (i * 37 + len) as u8).collect();
            let raw = RawCdr(body.clone());
            let dds = CDRSerializerAdapter::<RawCdr>::to_bytes(&raw).expect("serialise");
            assert_eq!(&dds[..], &body[..], "length {len}");
            let ours = msgs::encode(&raw).expect("encode");
            assert_eq!(&ours[4..], &body[..], "length {len}");
        }
    }
}
