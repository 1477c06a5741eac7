use kpe_node::commands::bench::{bench_boxes, fisheye_190_camera, kitti_camera};
use kpe_node::encoding::{EncodingParams, encode_sparse_batch};
use kpe_node::geometry::{CameraModel, LensMode};
use std::time::Instant;
fn main() {
    let which = std::env::args().nth(1).unwrap_or_default();
    let fish = CameraModel::new(&fisheye_190_camera(), LensMode::Auto, false).unwrap();
    let dist = CameraModel::new(&kitti_camera(true), LensMode::Auto, false).unwrap();
    let pin = CameraModel::new(&kitti_camera(false), LensMode::Auto, false).unwrap();
    let params = EncodingParams::default();
    let mut angles = vec![0.0f32; 10 * 30];
    let mut sparse = vec![0.0f32; params.sparse_len() * 30];
    for (name, m, boxes) in [
        ("pin", &pin, bench_boxes(1020, 1242.0, 375.0)),
        ("dist", &dist, bench_boxes(1020, 1242.0, 375.0)),
        ("fish", &fish, bench_boxes(1020, 1280.0, 1024.0)),
    ] {
        if !which.is_empty() && which != name {
            continue;
        }
        let mut best = f64::MAX;
        for _ in 0..5 {
            let t = Instant::now();
            let mut n = 0;
            for _ in 0..200 {
                for f in boxes.chunks_exact(30) {
                    encode_sparse_batch(
                        m,
                        std::hint::black_box(f),
                        &params,
                        &mut angles,
                        &mut sparse,
                    )
                    .unwrap();
                    n += 30;
                }
            }
            best = best.min(t.elapsed().as_nanos() as f64 / n as f64);
        }
        println!("{name} {best:.1} ns/roi");
    }
}
