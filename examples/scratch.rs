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
    for mode in 0..3 {
        let t = Instant::now();
        let mut n = 0;
        for _ in 0..2000 {
            for frame in boxes.chunks_exact(30) {
                let sp: &mut [f32] = if mode == 1 { &mut [] } else { &mut sparse };
                if mode == 2 {
                    for (i, b) in frame.iter().enumerate() {
                        let _ = encode_sparse(
                            &pin,
                            black_box(b),
                            &params,
                            &mut angles[i * 10..i * 10 + 10],
                            &mut sparse[i * 80..i * 80 + 80],
                        );
                    }
                } else {
                    let r = encode_sparse_batch(&pin, black_box(frame), &params, &mut angles, sp);
                    black_box(&r);
                }
                black_box((&angles, &sparse));
                n += 30;
            }
        }
        println!(
            "mode {mode}: {:.1} ns/roi",
            t.elapsed().as_nanos() as f64 / n as f64
        );
    }
}
