use kpe_node::commands::bench::{bench_boxes, kitti_camera};
use kpe_node::encoding::*;
use kpe_node::geometry::*;
use std::hint::black_box;
use std::time::Instant;
fn main() {
    let pin = CameraModel::new(&kitti_camera(false), LensMode::Auto, false).unwrap();
    let boxes = bench_boxes(1020, 1242.0, 375.0);
    let params = EncodingParams::default();
    let mut angles = vec![0.0f32; 10 * 30];
    let mut sparse = vec![0.0f32; params.sparse_len() * 30];
    let t = Instant::now();
    let mut n = 0;
    for _ in 0..6000 {
        for frame in boxes.chunks_exact(30) {
            let r = encode_sparse_batch(&pin, black_box(frame), &params, &mut angles, &mut sparse);
            black_box((&r, &angles, &sparse));
            n += 30;
        }
    }
    println!("{:.1} ns/roi", t.elapsed().as_nanos() as f64 / n as f64);
}
