//! A Rust consumer of kpe_node's shared-memory frames: prints one line per frame.
//!
//! `cargo run --release --example rust_subscriber -- [SERVICE] [FRAMES]`

use std::time::Duration;

use kpe_node::io::iceoryx2::{ShmSettings, ShmSubscriber};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let service = args.next().unwrap_or_else(|| "kpe/encodings".into());
    let frames: u64 = match args.next() {
        Some(n) => n.parse()?,
        None => 0,
    };
    let settings = ShmSettings {
        service,
        max_subscribers: 8,
        buffer_size: 2,
    };
    let sub = ShmSubscriber::new(&settings, "kpe_rust_subscriber")?;
    println!("listening on {}", settings.service);
    let mut got = 0;
    while frames == 0 || got < frames {
        let Some(frame) = sub.receive()? else {
            sub.wait(Duration::from_millis(5));
            continue;
        };
        let h = frame.header();
        let (rois, blocks) = frame.blocks()?;
        let first = rois
            .first()
            .map(|r| {
                format!(
                    " first box ({:.1}, {:.1})-({:.1}, {:.1})",
                    r.x_min, r.y_min, r.x_max, r.y_max
                )
            })
            .unwrap_or_default();
        println!(
            "#{} {}.{:09} {} ROIs, {} sparse + {} dense f32, {} crop bytes{first}",
            h.sequence,
            h.stamp_sec,
            h.stamp_nanosec,
            h.num_rois,
            blocks.sparse.len(),
            blocks.dense.len(),
            blocks.crops.len()
        );
        got += 1;
    }
    Ok(())
}
