//! ROS 2 CDR: a 4-byte encapsulation header, then the payload, through `cdr-encoding`.
//!
//! We write little endian (`00 01 00 00`) and read both byte orders. Decoding never trusts a
//! length field: `cdr-encoding` checks every length against the bytes present before it
//! slices, and its sequences give serde no size hint, so nothing is pre-allocated from one.

use byteorder::{BigEndian, LittleEndian};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Encapsulation identifiers of plain CDR (RTPS 9.4.2.12), by byte order.
const CDR_BE: [u8; 2] = [0x00, 0x00];
const CDR_LE: [u8; 2] = [0x00, 0x01];

#[derive(Debug, Error)]
pub enum CdrError {
    #[error("CDR payload of {0} bytes has no 4-byte encapsulation header")]
    MissingHeader(usize),
    #[error("unsupported CDR encapsulation {0:02x}{1:02x} (expected 0000 or 0001)")]
    UnknownEncapsulation(u8, u8),
    #[error("malformed CDR payload: {0}")]
    Malformed(String),
}

/// Serialises `msg` as little-endian CDR with its encapsulation header.
pub fn encode<T: Serialize>(msg: &T) -> Result<Vec<u8>, CdrError> {
    let mut buf = Vec::new();
    encode_into(msg, &mut buf)?;
    Ok(buf)
}

/// Like [`encode`], into a buffer that is cleared first and reused (no allocation once it
/// is large enough).
pub fn encode_into<T: Serialize>(msg: &T, buf: &mut Vec<u8>) -> Result<(), CdrError> {
    buf.clear();
    buf.extend_from_slice(&[CDR_LE[0], CDR_LE[1], 0, 0]);
    cdr_encoding::to_writer::<T, LittleEndian, _>(&mut *buf, msg)
        .map_err(|e| CdrError::Malformed(e.to_string()))
}

/// Deserialises a CDR payload (with its encapsulation header) of either byte order.
/// Trailing bytes (alignment padding some writers add) are ignored.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, CdrError> {
    decode_borrowed(bytes)
}

/// Like [`decode`], for a type that borrows its strings and byte sequences from `bytes`
/// (no copy, no allocation).
pub fn decode_borrowed<'de, T: Deserialize<'de>>(bytes: &'de [u8]) -> Result<T, CdrError> {
    let (big_endian, payload) = split_encapsulation(bytes)?;
    let malformed = |e: cdr_encoding::Error| CdrError::Malformed(e.to_string());
    match big_endian {
        false => cdr_encoding::from_bytes::<T, LittleEndian>(payload)
            .map(|(v, _)| v)
            .map_err(malformed),
        true => cdr_encoding::from_bytes::<T, BigEndian>(payload)
            .map(|(v, _)| v)
            .map_err(malformed),
    }
}

/// The payload after the encapsulation header, and whether it is big endian.
pub(crate) fn split_encapsulation(bytes: &[u8]) -> Result<(bool, &[u8]), CdrError> {
    let (header, payload) = bytes
        .split_at_checked(4)
        .ok_or(CdrError::MissingHeader(bytes.len()))?;
    match [header[0], header[1]] {
        CDR_LE => Ok((false, payload)),
        CDR_BE => Ok((true, payload)),
        [a, b] => Err(CdrError::UnknownEncapsulation(a, b)),
    }
}
