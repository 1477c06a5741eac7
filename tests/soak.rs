//! A short soak (the README's figure is the million-frame run of `kpe_bench soak`):
//! resident memory must not grow after warm-up.

mod common;

#[test]
fn memory_is_flat_after_warm_up() {
    let (code, out, err) = common::kpe_bench(&["soak", "50000", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(v["frames"], 50000);
    assert_eq!(v["frames_encoded"], 50000);
    let warm = v["rss_after_warmup_kib"].as_u64().expect("rss");
    let end = v["rss_end_kib"].as_u64().expect("rss");
    assert!(warm > 0, "no /proc/self/status?");
    // Allocator noise only: well under one frame's worth of output per 1000 frames.
    assert!(end <= warm + 256, "RSS grew from {warm} KiB to {end} KiB");
}
