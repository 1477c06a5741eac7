//! `DetectionBoxes`: what the pipeline reads of a `vision_msgs/Detection2DArray` (the
//! header, and each detection's box and id), in buffers a caller reuses frame after frame.
//!
//! [`DetectionBoxes::read_cdr`] reads it straight from CDR, by hand: serde's derived decode
//! builds every detection as owned values (its header, its hypotheses and three strings: four
//! allocations a box, then as many frees) and visits the 44 doubles of each hypothesis one by
//! one, though nothing reads them. This reader steps over what it does not keep and accepts
//! and refuses exactly the messages the serde path does, with the same error text (a test
//! compares the two on valid, cut and corrupted messages).

use super::builtin_interfaces::Time;
use super::cdr::{CdrError, split_encapsulation};
use super::std_msgs::Header;
use super::vision_msgs::{BoundingBox2D, Detection2DArray, Point2D, Pose2D};

/// The boxes of one detections message, with their ids.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DetectionBoxes {
    pub header: Header,
    boxes: Vec<BoundingBox2D>,
    /// Every id, one after another; `id_ends[i]` is where box `i`'s ends.
    ids: String,
    id_ends: Vec<usize>,
}

impl DetectionBoxes {
    /// Empty, its buffers kept.
    pub fn clear(&mut self) {
        self.header.stamp = Time::default();
        self.header.frame_id.clear();
        self.boxes.clear();
        self.ids.clear();
        self.id_ends.clear();
    }

    pub fn len(&self) -> usize {
        self.boxes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.boxes.is_empty()
    }

    /// Heap bytes the buffers hold, used or not.
    pub fn capacity_bytes(&self) -> usize {
        self.header.frame_id.capacity()
            + self.boxes.capacity() * std::mem::size_of::<BoundingBox2D>()
            + self.ids.capacity()
            + self.id_ends.capacity() * std::mem::size_of::<usize>()
    }

    pub fn push(&mut self, bbox: BoundingBox2D, id: &str) {
        self.boxes.push(bbox);
        self.ids.push_str(id);
        self.id_ends.push(self.ids.len());
    }

    /// Each detection's box and id, in message order.
    pub fn iter(&self) -> impl Iterator<Item = (&BoundingBox2D, &str)> {
        let starts = std::iter::once(0).chain(self.id_ends.iter().copied());
        let ids = starts
            .zip(self.id_ends.iter().copied())
            .map(|(start, end)| self.ids.get(start..end).unwrap_or_default());
        self.boxes.iter().zip(ids)
    }

    /// Replaces the contents with those of a decoded message.
    pub fn fill_from(&mut self, msg: &Detection2DArray) {
        self.clear();
        self.header.stamp = msg.header.stamp;
        self.header.frame_id.push_str(&msg.header.frame_id);
        for d in &msg.detections {
            self.push(d.bbox, &d.id);
        }
    }

    /// Replaces the contents with a CDR `Detection2DArray` (encapsulation header included, either
    /// byte order, trailing bytes ignored). On an error the contents are unspecified.
    pub fn read_cdr(&mut self, bytes: &[u8]) -> Result<(), CdrError> {
        self.clear();
        let (big_endian, payload) = split_encapsulation(bytes)?;
        let mut r = Reader {
            data: payload,
            pos: 0,
            big_endian,
        };
        self.read_message(&mut r).map_err(ReadError::into_cdr)
    }

    fn read_message(&mut self, r: &mut Reader<'_>) -> Result<(), ReadError> {
        self.header.stamp = r.time()?;
        self.header.frame_id.push_str(r.str()?);
        // Each detection takes at least a few bytes, so a hostile count ends at the data's end.
        for _ in 0..r.u32()? {
            r.time()?;
            r.str()?;
            for _ in 0..r.u32()? {
                r.str()?;
                // The score, the pose (7) and its covariance (36): doubles nothing reads.
                r.skip_f64s(44)?;
            }
            let bbox = BoundingBox2D {
                center: Pose2D {
                    position: Point2D {
                        x: r.f64()?,
                        y: r.f64()?,
                    },
                    theta: r.f64()?,
                },
                size_x: r.f64()?,
                size_y: r.f64()?,
            };
            let id = r.str()?;
            self.push(bbox, id);
        }
        Ok(())
    }
}

/// Why a read stopped, worded as `cdr-encoding` words it.
enum ReadError {
    Eof,
    Utf8(std::str::Utf8Error),
}

impl ReadError {
    fn into_cdr(self) -> CdrError {
        CdrError::Malformed(match self {
            Self::Eof => "unexpected end of input".into(),
            Self::Utf8(e) => format!("UTF-8 error: {e}"),
        })
    }
}

/// A cursor over a CDR payload; alignment counts from the payload's start.
struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    big_endian: bool,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], ReadError> {
        let end = self.pos.checked_add(n).ok_or(ReadError::Eof)?;
        let bytes = self.data.get(self.pos..end).ok_or(ReadError::Eof)?;
        self.pos = end;
        Ok(bytes)
    }

    fn aligned<const N: usize>(&mut self) -> Result<[u8; N], ReadError> {
        let pad = (N - self.pos % N) % N;
        self.take(pad)?;
        let mut out = [0; N];
        out.copy_from_slice(self.take(N)?);
        Ok(out)
    }

    fn u32(&mut self) -> Result<u32, ReadError> {
        let b = self.aligned::<4>()?;
        Ok(match self.big_endian {
            true => u32::from_be_bytes(b),
            false => u32::from_le_bytes(b),
        })
    }

    fn f64(&mut self) -> Result<f64, ReadError> {
        let b = self.aligned::<8>()?;
        Ok(match self.big_endian {
            true => f64::from_be_bytes(b),
            false => f64::from_le_bytes(b),
        })
    }

    /// `n` doubles, one after another once the first is aligned.
    fn skip_f64s(&mut self, n: usize) -> Result<(), ReadError> {
        self.f64()?;
        self.take(8 * (n - 1)).map(|_| ())
    }

    fn time(&mut self) -> Result<Time, ReadError> {
        let sec = self.u32()? as i32;
        Ok(Time {
            sec,
            nanosec: self.u32()?,
        })
    }

    /// A string: its length counts a terminating NUL, which is dropped whatever it holds
    /// (and a length of 0 is an empty string), as `cdr-encoding` does.
    fn str(&mut self) -> Result<&'a str, ReadError> {
        let len = self.u32()? as usize;
        let bytes = self.take(len)?;
        let text = bytes.split_last().map_or(bytes, |(_, text)| text);
        std::str::from_utf8(text).map_err(ReadError::Utf8)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::geometry_msgs::PoseWithCovariance;
    use crate::msgs::vision_msgs::{Detection2D, ObjectHypothesis, ObjectHypothesisWithPose};
    use crate::msgs::{decode, encode};
    use byteorder::BigEndian;

    /// A message whose every field differs, with 0 to 2 hypotheses a detection and
    /// strings of lengths that move the alignment around.
    fn message(n: usize) -> Detection2DArray {
        let text = |k: usize| "é-xyz".repeat(k % 4) + &"a".repeat(k % 3);
        let detections = (0..n)
            .map(|i| {
                let f = i as f64;
                let result = |j: usize| ObjectHypothesisWithPose {
                    hypothesis: ObjectHypothesis {
                        class_id: text(i + j),
                        score: 0.5 + f,
                    },
                    pose: PoseWithCovariance {
                        covariance: [f + j as f64; 36],
                        ..PoseWithCovariance::default()
                    },
                };
                Detection2D {
                    header: Header {
                        stamp: Time {
                            sec: -(i as i32),
                            nanosec: 7,
                        },
                        frame_id: text(i + 1),
                    },
                    results: (0..i % 3).map(result).collect(),
                    bbox: BoundingBox2D {
                        center: Pose2D {
                            position: Point2D {
                                x: 1.5 * f,
                                y: -2.25 * f,
                            },
                            theta: 0.125 * f,
                        },
                        size_x: 10.0 + f,
                        size_y: f64::from_bits(0x7ff8_0000_0000_0001 + i as u64),
                    },
                    id: text(i + 2),
                }
            })
            .collect();
        Detection2DArray {
            header: Header {
                stamp: Time {
                    sec: 1_700_000_000,
                    nanosec: 123,
                },
                frame_id: "cam".into(),
            },
            detections,
        }
    }

    /// What the serde path makes of `bytes`, in the same form (or its error's text).
    fn through_serde(bytes: &[u8]) -> Result<DetectionBoxes, String> {
        let msg = decode::<Detection2DArray>(bytes).map_err(|e| e.to_string())?;
        let mut out = DetectionBoxes::default();
        out.fill_from(&msg);
        Ok(out)
    }

    fn by_hand(bytes: &[u8]) -> Result<DetectionBoxes, String> {
        let mut out = DetectionBoxes::default();
        out.read_cdr(bytes).map_err(|e| e.to_string())?;
        Ok(out)
    }

    /// Equal, NaN payloads included: boxes compared bit for bit.
    fn same(a: &Result<DetectionBoxes, String>, b: &Result<DetectionBoxes, String>) -> bool {
        let bits = |d: &DetectionBoxes| {
            let f = |b: &BoundingBox2D| {
                let c = &b.center;
                [c.position.x, c.position.y, c.theta, b.size_x, b.size_y].map(f64::to_bits)
            };
            let boxes: Vec<_> = d.iter().map(|(b, id)| (f(b), id.to_string())).collect();
            (d.header.clone(), boxes)
        };
        match (a, b) {
            (Ok(a), Ok(b)) => bits(a) == bits(b),
            (Err(a), Err(b)) => a == b,
            _ => false,
        }
    }

    fn big_endian(msg: &Detection2DArray) -> Vec<u8> {
        let mut bytes = vec![0, 0, 0, 0];
        cdr_encoding::to_writer::<_, BigEndian, _>(&mut bytes, msg).expect("encode");
        bytes
    }

    #[test]
    fn reads_what_serde_reads_in_both_byte_orders() {
        for n in [0, 1, 2, 5, 17] {
            let msg = message(n);
            for bytes in [encode(&msg).expect("encode"), big_endian(&msg)] {
                let hand = by_hand(&bytes);
                assert!(same(&hand, &through_serde(&bytes)), "{n} detections");
                let hand = hand.expect("valid");
                assert_eq!(hand.len(), n);
                let ids: Vec<_> = hand.iter().map(|(_, id)| id.to_string()).collect();
                let want: Vec<_> = msg.detections.iter().map(|d| d.id.clone()).collect();
                assert_eq!(ids, want);
            }
        }
    }

    #[test]
    fn refuses_what_serde_refuses_with_the_same_words() {
        let bytes = encode(&message(6)).expect("encode");
        for cut in 0..bytes.len() {
            let cut = &bytes[..cut];
            assert!(
                same(&by_hand(cut), &through_serde(cut)),
                "cut at {}",
                cut.len()
            );
        }
        // Every byte set to a few values that break lengths, counts, UTF-8 and NULs.
        for at in 0..bytes.len() {
            for v in [0x00, 0x01, 0x7f, 0x80, 0xc3, 0xff] {
                let mut b = bytes.clone();
                b[at] = v;
                assert!(
                    same(&by_hand(&b), &through_serde(&b)),
                    "byte {at} set to {v:#x}"
                );
            }
        }
    }

    #[test]
    fn a_buffer_read_again_holds_only_the_new_message() {
        let mut d = DetectionBoxes::default();
        d.read_cdr(&encode(&message(9)).expect("encode"))
            .expect("first");
        let small = encode(&message(2)).expect("encode");
        d.read_cdr(&small).expect("second");
        assert!(same(&Ok(d), &through_serde(&small)));
    }
}
