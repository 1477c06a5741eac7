//! Little-endian CDR written by hand for the two messages a replay writes per frame (the
//! encodings and their annotations): floats copied in bulk and no serde walk, byte-identical
//! to `msgs::cdr` (tests compare the two).

use crate::msgs::builtin_interfaces::Time;
use crate::msgs::std_msgs::Header;

/// Little-endian CDR primitives, aligned relative to the payload after the 4-byte
/// encapsulation header. Hand-written for bulk float copies; `msgs::cdr` covers the rest.
pub(super) struct CdrWriter<'a> {
    buf: &'a mut Vec<u8>,
}

impl<'a> CdrWriter<'a> {
    /// A writer into `buf`, emptied and given the little-endian encapsulation header.
    pub(super) fn start(buf: &'a mut Vec<u8>) -> Self {
        buf.clear();
        buf.extend_from_slice(&[0, 1, 0, 0]);
        Self { buf }
    }
    pub(super) fn align(&mut self, n: usize) {
        let pos = self.buf.len() - 4;
        let pad = (n - pos % n) % n;
        self.buf.resize(self.buf.len() + pad, 0);
    }
    pub(super) fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    pub(super) fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub(super) fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub(super) fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub(super) fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }
    pub(super) fn bytes(&mut self, v: &[u8]) {
        self.u32(v.len() as u32);
        self.buf.extend_from_slice(v);
    }
    pub(super) fn f32s(&mut self, v: &[f32]) {
        self.u32(v.len() as u32);
        // On a little-endian machine a float's bytes are already CDR's: one copy.
        #[cfg(target_endian = "little")]
        self.buf.extend_from_slice(bytemuck::cast_slice(v));
        #[cfg(not(target_endian = "little"))]
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }
    pub(super) fn time(&mut self, t: &Time) {
        self.i32(t.sec);
        self.u32(t.nanosec);
    }
    pub(super) fn header(&mut self, h: &Header) {
        self.time(&h.stamp);
        self.string(&h.frame_id);
    }
}
