//! Faults on the wire (issue 18), made by nftables inside the private network namespace
//! (`tests/scripts/netns.sh`): random loss of every UDP datagram on loopback, a link that
//! goes down for 5 s and one that stays down past the peers' lease, and a subscriber that
//! reads slower than the node publishes. The peers
//! are Cyclone DDS 11 (`tests/peers/dds_peer.py`); every encoding is checked in f64.

mod common;

use common::in_netns;

#[test]
fn at_30_percent_loss_every_frame_arrives_once_and_in_order() {
    // Loss both ways from before the publisher starts: discovery, data and repairs all
    // suffer it. Before the RustDDS lease patch one run in three lost the frames after a
    // Cyclone participant's single dropped SPDP announcement; before the patch that
    // forgets a lost participant's discovery samples, about one in ten never matched: a
    // publisher the node expired before the publisher had learned of the node was never
    // discovered again (docs/reliability.md).
    let (ok, out) = in_netns("lossy_link.sh", &[("LOSS", "30"), ("N", "24")]);
    assert!(ok, "{out}");
    assert!(out.contains("arrived 24 encodings, 24 distinct"), "{out}");
    assert!(
        common::number_after(&out, "datagrams dropped: ") > 50,
        "{out}"
    );
    assert!(
        out.contains("kpe_node: 24 frames in, 24 encoded, 24 published, 0 refused by DDS"),
        "{out}"
    );
    let checked = common::number_after(&out, "24 camera infos; ");
    assert!(checked >= 24 * 18, "{out}");
}

/// Runs `link_down.sh` with `env` (logs in a test folder named `name`), asserts that it
/// succeeded, and checks what every outage run must show: at most 2 frames during the
/// outage (a datagram already past the filter when it closes may still arrive), at least 20
/// before and after it, and the first after it within `resumed_within_s`.
fn link_down(name: &str, env: &[(&str, &str)], resumed_within_s: f64) -> (String, common::Outage) {
    let dir = common::temp_dir(name);
    let mut env = env.to_vec();
    env.push(("DIR", dir.to_str().expect("utf8")));
    let (ok, out) = in_netns("link_down.sh", &env);
    assert!(ok, "{out}");
    let o = common::outage_arrivals(&out);
    assert!(
        out.contains("outside the outage: every one arrived"),
        "{out}"
    );
    for l in out
        .lines()
        .filter(|l| l.starts_with("outage ") || l.starts_with("sent "))
    {
        println!("{l}");
    }
    assert!(o.during <= 2, "{out}");
    assert!(o.before >= 20 && o.after >= 20, "{out}");
    let first = o
        .first_after_s
        .unwrap_or_else(|| panic!("no frame after the outage\n{out}"));
    assert!(
        first <= resumed_within_s,
        "frames resumed {first} s after recovery\n{out}"
    );
    (out, o)
}

#[test]
fn a_link_down_for_5_s_resumes_within_2_s_and_counts_the_loss() {
    // 150 frames at 10 Hz with best-effort inputs: about 50 fall into the outage.
    let (out, o) = link_down("link_down", &[], 0.5);
    assert!(
        out.contains("the first sent after recovery arrived: yes"),
        "{out}"
    );
    // The node kept running and counted what the outage took, in diagnostics too.
    let lost = common::number_after(&out, "input messages lost in transit ");
    let frames_in = common::number_after(&out, "kpe_node: ");
    assert!(lost >= 60, "{out}");
    assert_eq!(frames_in, o.before + o.during + o.after, "{out}");
    assert!(150 * 2 - 2 * frames_in <= lost + 6, "{out}");
}

#[test]
fn a_link_down_past_the_peers_lease_resumes_once_they_are_discovered_again() {
    // 15 s down, longer than the Cyclone participants' 10 s lease: the node loses both
    // peers and all their endpoints. Cyclone re-announces a participant, and re-sends its
    // endpoints, under the sequence numbers the node had already seen; before the RustDDS
    // patch that forgets a lost participant's discovery samples, no frame ever came back.
    // 300 frames at 10 Hz, the outage from 8 s to 23 s: about 70 after it. Rediscovery
    // waits for the peers' next announcements (Cyclone: every few seconds), hence 10 s.
    let env = [("OUTAGE", "15"), ("FRAMES", "300")];
    let (out, o) = link_down("link_down_15_s", &env, 10.0);
    assert!(out.contains("outage 15."), "{out}");
    let frames_in = common::number_after(&out, "kpe_node: ");
    assert_eq!(frames_in, o.before + o.during + o.after, "{out}");
}

#[test]
fn a_slow_subscriber_never_holds_up_the_node_and_its_loss_is_counted() {
    let (ok, out) = in_netns("slow_subscriber.sh", &[]);
    assert!(ok, "{out}");
    // The fast listener got every frame, once, in order, as fast as they were sent.
    assert!(out.contains("arrived 150 encodings, 150 distinct"), "{out}");
    assert!(
        out.contains("kpe_node: 150 frames in, 150 encoded, 150 published, 0 refused by DDS"),
        "{out}"
    );
    // On time: every frame reached the fast listener within 0.5 s of its sending.
    let max_latency = out
        .split("latency per frame: max ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|t| t.parse::<f64>().ok())
        .unwrap_or_else(|| panic!("no per-frame latency\n{out}"));
    assert!(max_latency < 0.5, "{out}");
    assert!(out.contains("s over 150 frames"), "{out}");
    // The slow one read a few; what it never got was replaced in the writer, and counted.
    // Its own count and the node's agree: every frame it missed was replaced, except at
    // most the writer's last `qos.output_depth` (30), still held for it when it stopped.
    let read = common::number_after(&out, "slow subscriber read ");
    let missed = common::number_after(&out, "by its own count it missed ");
    let replaced = common::number_after(&out, "lost in transit, ");
    assert!(read < 50, "{out}");
    assert_eq!(read + missed, 150, "{out}");
    assert!(replaced <= missed && missed <= replaced + 30, "{out}");
    println!("{}: node replaced {replaced}", common::peer_line(&out));
    for l in out
        .lines()
        .filter(|l| l.starts_with("latency") || l.starts_with("slow"))
    {
        println!("{l}");
    }
}

#[test]
fn a_keep_all_output_refuses_frames_beyond_its_depth_and_counts_them() {
    // qos.output_history keep_all, qos.output_depth 20: the slow subscriber's unacknowledged
    // frames fill the writer, and from then on frames are refused at once (counted), never
    // waited for; every frame that was published reaches the other listener.
    let (ok, out) = in_netns(
        "slow_subscriber.sh",
        &[
            (
                "NODE_ARGS",
                "-p qos.output_history:=keep_all -p qos.output_depth:=20",
            ),
            ("LISTEN", "150 150 25"),
        ],
    );
    assert!(ok, "{out}");
    let published = common::number_after(&out, "150 encoded, ");
    let refused = common::number_after(&out, "published, ");
    assert_eq!(published + refused, 150, "{out}");
    assert!(refused >= 50, "{out}");
    assert!(
        out.contains(&format!(
            "arrived {published} encodings, {published} distinct"
        )),
        "{out}"
    );
    assert!(out.contains("0 frames replaced unacknowledged"), "{out}");
}
