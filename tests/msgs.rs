//! CDR round trips for every message type, both byte orders, and malformed payloads that
//! must fail cleanly, with allocations bounded by the payload's size (not by length fields).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use byteorder::BigEndian;
use kpe_node::msgs::builtin_interfaces::Time;
use kpe_node::msgs::diagnostic_msgs::DiagnosticArray;
use kpe_node::msgs::kpe_msgs::RoiEncodingArray;
use kpe_node::msgs::sensor_msgs::{CameraInfo, Image};
use kpe_node::msgs::vision_msgs::{BoundingBox2DArray, Detection2DArray};
use kpe_node::msgs::{RosMessage, decode, encode, schema};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// Counts the largest single allocation and the total, of the current thread only (tests run
/// in parallel), to check decoders never size one by a length field.
struct Counting;

thread_local! {
    static LARGEST: Cell<usize> = const { Cell::new(0) };
    static TOTAL: Cell<usize> = const { Cell::new(0) };
}

fn note(size: usize) {
    // `try_with`: thread-local storage may be gone while a thread shuts down.
    let _ = LARGEST.try_with(|c| c.set(c.get().max(size)));
    let _ = TOTAL.try_with(|c| c.set(c.get() + size));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        note(l.size());
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        note(new);
        unsafe { System.realloc(p, l, new) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

fn round_trip<T: RosMessage + PartialEq + std::fmt::Debug + Serialize + DeserializeOwned>(v: &T) {
    let bytes = encode(v).expect("encode");
    assert_eq!(&bytes[..4], &[0, 1, 0, 0], "{}", T::TYPE_NAME);
    let back: T = decode(&bytes).expect("decode");
    assert_eq!(&back, v, "{}", T::TYPE_NAME);
    assert_eq!(encode(&back).expect("re-encode"), bytes, "{}", T::TYPE_NAME);
    // Big endian in, same values.
    let mut be = vec![0, 0, 0, 0];
    be.extend(cdr_encoding::to_vec::<T, BigEndian>(v).expect("be"));
    assert_eq!(
        &decode::<T>(&be).expect("decode be"),
        v,
        "{} big endian",
        T::TYPE_NAME
    );
    assert!(
        schema::full_definition(T::TYPE_NAME).is_some(),
        "{} has a schema",
        T::TYPE_NAME
    );
    // Every strict prefix is an error, never a panic (trailing padding aside).
    for cut in 0..bytes.len().saturating_sub(3) {
        assert!(
            decode::<T>(&bytes[..cut]).is_err(),
            "{} cut at {cut}",
            T::TYPE_NAME
        );
    }
}

#[test]
fn every_type_round_trips() {
    round_trip(&Time {
        sec: -5,
        nanosec: 999_999_999,
    });
    round_trip(&common::header("frame"));
    round_trip(&common::camera_info());
    round_trip(&common::image());
    round_trip(&common::detections());
    round_trip(&common::detection(2));
    round_trip(&common::detection(1).bbox);
    round_trip(&common::detection(1).results[0]);
    round_trip(&common::detection(1).results[0].hypothesis);
    round_trip(&common::detection(1).results[0].pose);
    round_trip(&common::detection(1).results[0].pose.pose);
    round_trip(&common::detection(1).results[0].pose.pose.orientation);
    round_trip(&common::detection(1).results[0].pose.pose.position);
    round_trip(&common::detection(1).bbox.center);
    round_trip(&common::detection(1).bbox.center.position);
    round_trip(&BoundingBox2DArray {
        header: common::header("x"),
        boxes: vec![common::detection(1).bbox; 3],
    });
    round_trip(&common::camera_info().roi);
    round_trip(&common::diagnostics());
    round_trip(&common::diagnostics().status[0]);
    round_trip(&common::diagnostics().status[0].values[0]);
    round_trip(&common::roi_encoding());
    round_trip(&common::roi_array());
    round_trip(&RoiEncodingArray::default());
}

fn decode_limited<T: DeserializeOwned>(payload: &[u8]) -> bool {
    LARGEST.with(|c| c.set(0));
    TOTAL.with(|c| c.set(0));
    let ok = decode::<T>(payload).is_ok();
    let (largest, total) = (LARGEST.with(Cell::get), TOTAL.with(Cell::get));
    // Decoded structs are larger in memory than on the wire (an empty string is 5 bytes of CDR
    // and a 24-byte String), so the bound is a small multiple of the payload, never a length
    // field's claim (a Vec's first allocation holds four elements of up to ~1 KiB).
    assert!(
        largest <= 8 * payload.len() + 4096,
        "largest allocation {largest} for a {}-byte payload",
        payload.len()
    );
    assert!(
        total <= 16 * payload.len() + 16384,
        "allocated {total} in all for a {}-byte payload",
        payload.len()
    );
    ok
}

#[test]
fn malformed_payloads_fail_cleanly() {
    // No header, short header, unknown encapsulation (PL_CDR_BE, XCDR2).
    assert!(decode::<Time>(&[]).is_err());
    assert!(decode::<Time>(&[0, 1]).is_err());
    assert!(decode::<Time>(&[0, 2, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0]).is_err());
    assert!(decode::<Time>(&[0, 7, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0]).is_err());
    assert!(decode::<Time>(&[0, 1, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0]).is_ok());

    // A sequence length of 0xFFFFFFF0 in each variable-length place.
    let huge = 0xFFFF_FFF0u32.to_le_bytes();
    let mut image = encode(&common::image()).expect("image");
    // Header: stamp 8 bytes, frame_id length at 12 (4 + 8).
    image[12..16].copy_from_slice(&huge);
    assert!(!decode_limited::<Image>(&image));
    let mut arr = encode(&Detection2DArray {
        header: common::header(""),
        detections: vec![],
    })
    .expect("arr");
    let n = arr.len();
    arr[n - 4..].copy_from_slice(&huge);
    assert!(!decode_limited::<Detection2DArray>(&arr));
    let mut info = encode(&CameraInfo::default()).expect("info");
    // d's length follows header (8 + 4 + 1 -> 16 with padding), height, width, model (4 + 1).
    let d_len_at = 4 + 16 + 8 + 8;
    assert_eq!(&info[d_len_at..d_len_at + 4], &[0, 0, 0, 0]);
    info[d_len_at..d_len_at + 4].copy_from_slice(&huge);
    assert!(!decode_limited::<CameraInfo>(&info));
    let mut enc = encode(&RoiEncodingArray::default()).expect("enc");
    let n = enc.len();
    enc[n - 4..].copy_from_slice(&huge);
    assert!(!decode_limited::<RoiEncodingArray>(&enc));

    // Invalid UTF-8 in a string.
    let mut h = encode(&common::header("abcd")).expect("h");
    h[16] = 0xFF;
    assert!(decode::<kpe_node::msgs::std_msgs::Header>(&h).is_err());

    // A bool of 7 (RegionOfInterest.do_rectify is its last byte).
    let mut roi = encode(&common::camera_info().roi).expect("roi");
    let n = roi.len();
    roi[n - 1] = 7;
    assert!(decode::<kpe_node::msgs::sensor_msgs::RegionOfInterest>(&roi).is_err());

    // Garbage of every length: errors or values, never a panic or a large allocation.
    let mut state = 12345u64;
    for len in 0..600 {
        let mut g = vec![0u8, 1, 0, 0];
        for _ in 0..len {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
            g.push((state >> 56) as u8);
        }
        decode_limited::<RoiEncodingArray>(&g);
        decode_limited::<Detection2DArray>(&g);
        decode_limited::<CameraInfo>(&g);
        decode_limited::<Image>(&g);
        decode_limited::<DiagnosticArray>(&g);
    }
}
