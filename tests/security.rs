//! SROS2 and hostile DDS traffic (issue 16), inside the private network namespace:
//! `ROS_SECURITY_*` as rcl reads them, and forged DATA_FRAG submessages that declare
//! gigabyte samples.

mod common;

use std::path::PathBuf;
use std::process::Command;

fn script(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/scripts")
        .join(name)
}

/// `bash -c CMD` inside the namespace, with `env`: `(exit code, stdout, stderr)`.
fn in_netns(cmd: &str, env: &[(&str, &str)]) -> (i32, String, String) {
    common::require_debian_packages(common::NETNS_PACKAGES, "the private network namespace");
    let out = Command::new("bash")
        .arg(script("netns.sh"))
        .args(["bash", "-c", cmd])
        .env("KPE", env!("CARGO_BIN_EXE_kpe_node"))
        .env("PY", common::python())
        .env_remove("ROS_SECURITY_ENABLE")
        .env_remove("ROS_SECURITY_KEYSTORE")
        .env_remove("ROS_SECURITY_STRATEGY")
        .env_remove("ROS_SECURITY_ENCLAVE_OVERRIDE")
        .envs(env.iter().copied())
        .output()
        .expect("run the namespace script");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn hostile_data_frag_cannot_make_the_node_reserve_memory() {
    let cmd = format!("bash {}", script("datafrag_flood.sh").display());
    let (code, out, err) = in_netns(&cmd, &[]);
    let all = format!("{out}{err}");
    assert_eq!(code, 0, "{all}");
    // The forged writers were sent ...
    assert!(all.contains("sent 32000 datagrams"), "{all}");
    for l in all
        .lines()
        .filter(|l| l.starts_with("rss ") || l.starts_with("flood ") || l.starts_with("kpe_node: "))
    {
        println!("{l}");
    }
    // ... while frames flowed (from the publisher's 10th frame, ending before its 60th) ...
    let from = common::number_after(&all, "flood from frame ");
    let to = common::number_after(&all, " to frame ");
    assert!(from >= 10 && to < 60, "{all}");
    // ... the node refused them, by its own count ...
    let refused = common::number_after(&all, "frames replaced unacknowledged; ");
    assert!(refused >= 1500, "{all}");
    // ... and its peak resident size stayed within 16 MiB of idle, its peak virtual size
    // (what it reserved, touched or not) within 8 MiB: fragment buffers hold what arrived,
    // not what the first fragment declared (RustDDS patch 0012; before it, +1 GiB) ...
    let idle = common::number_after(&all, "rss idle ");
    let peak = common::number_after(&all, "KiB peak ");
    assert!(
        peak < idle + 16 * 1024,
        "idle {idle} KiB, peak {peak} KiB: {all}"
    );
    let idle_size = common::number_after(&all, "size idle ");
    let peak_size = all
        .split("size idle ")
        .nth(1)
        .and_then(|r| r.split("KiB peak ").nth(1))
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse::<u64>().ok())
        .unwrap_or_else(|| panic!("{all}"));
    assert!(peak_size < idle_size + 8 * 1024, "{all}");
    // ... while every frame of the well-behaved peer was encoded and received, once each, in
    // order, its ROIs checked in f64 (20 a frame).
    assert!(
        all.contains("kpe_node: 60 frames in, 60 encoded, 60 published"),
        "{all}"
    );
    assert!(
        all.contains("received 60 encodings, 60 detections"),
        "{all}"
    );
    let checked = common::number_after(&all, " camera infos; ");
    assert!(checked >= 1080, "{all}");
}

#[test]
fn enforce_with_a_missing_enclave_exits_1_naming_it() {
    let dir = common::temp_dir("security_enforce");
    let ks = dir.join("ks");
    let make = format!(
        "bash {} {} /other_node",
        script("make_keystore.sh").display(),
        ks.display()
    );
    let (code, _, err) = in_netns(&make, &[]);
    assert_eq!(code, 0, "{err}");
    let ks = ks.to_str().expect("utf8");
    let enforce = [
        ("ROS_SECURITY_ENABLE", "true"),
        ("ROS_SECURITY_STRATEGY", "Enforce"),
        ("ROS_SECURITY_KEYSTORE", ks),
    ];
    for sub in ["run", "record --out /dev/null"] {
        let (code, out, err) = in_netns(&format!("timeout 20 \"$KPE\" {sub}"), &enforce);
        assert_eq!(code, 1, "{sub}: {out}{err}");
        let lines: Vec<&str> = err.lines().collect();
        assert_eq!(lines.len(), 1, "{sub}: {err}");
        let want = if sub == "run" {
            "kpe_encoder"
        } else {
            "kpe_record"
        };
        assert!(
            lines[0].contains(&format!("{ks}/enclaves/{want}")) && lines[0].contains("not found"),
            "{sub}: {err}"
        );
    }
    // An enclave missing one file: the line names that file.
    std::fs::remove_file(dir.join("ks/enclaves/other_node/permissions.p7s")).expect("rm");
    let (code, _, err) = in_netns(
        "timeout 20 \"$KPE\" run --ros-args -r __node:=other_node",
        &enforce,
    );
    assert_eq!(code, 1, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("enclaves/other_node/permissions.p7s"), "{err}");
    // Enforce without a keystore at all.
    let (code, _, err) = in_netns(
        "timeout 20 \"$KPE\" run",
        &[
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_STRATEGY", "Enforce"),
        ],
    );
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("ROS_SECURITY_KEYSTORE is not set"), "{err}");
}

#[test]
fn permissive_without_a_keystore_runs_unsecured_and_says_so_once() {
    // The node runs (and exits 0 on SIGINT); one line says it is unsecured, and its
    // diagnostics say security is off.
    let cmd = "timeout 60 \"$PY\" \"$PEERS/dds_peer.py\" diag security 20 >\"$TMPDIR_DIAG\" & peer=$!; \
               \"$KPE\" run & node=$!; wait $peer; kill -INT $node; wait $node; rc=$?; \
               cat \"$TMPDIR_DIAG\"; exit $rc";
    let dir = common::temp_dir("security_permissive");
    let diag = dir.join("diag.out");
    let (code, out, err) = in_netns(
        cmd,
        &[
            ("ROS_SECURITY_ENABLE", "true"),
            ("TMPDIR_DIAG", diag.to_str().expect("utf8")),
            ("PEERS", concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peers")),
        ],
    );
    assert_eq!(code, 0, "{out}{err}");
    let said: Vec<&str> = err
        .lines()
        .filter(|l| l.contains("running without security"))
        .collect();
    assert_eq!(said.len(), 1, "{err}");
    assert!(
        said[0].contains("ROS_SECURITY_KEYSTORE is not set"),
        "{err}"
    );
    assert!(
        out.contains("security=off (permissive: no usable enclave)"),
        "{out}"
    );
}

#[test]
fn secured_node_serves_cyclone_0_10_and_refuses_outsiders() {
    secured_cyclone_run("pkcs8");
}

/// Identity keys as `openssl ec` writes them (SEC1 `EC PRIVATE KEY`), which Cyclone DDS and
/// Fast DDS read: the same secured run (RustDDS patch 0011 reads keys through OpenSSL).
#[test]
fn sec1_identity_keys_are_read_as_openssl_reads_them() {
    let all = secured_cyclone_run("sec1");
    assert!(
        all.contains("make_keystore: /kpe_encoder key in SEC1 (EC PRIVATE KEY)"),
        "{all}"
    );
}

/// Secured Cyclone 0.10 peers around a secured node, keys in `key_format`; returns the output.
fn secured_cyclone_run(key_format: &str) -> String {
    let py10 = common::cyclone_010_python();
    let dir = common::temp_dir(&format!("security_cyclone_{key_format}"));
    let cmd = format!("bash {}", script("secure_cyclone.sh").display());
    let (code, out, err) = in_netns(
        &cmd,
        &[
            ("PY10", py10.as_str()),
            ("DIR", dir.to_str().expect("utf8")),
            ("KEY_FORMAT", key_format),
        ],
    );
    let all = format!("{out}{err}");
    assert_eq!(code, 0, "{all}");
    // Secured Cyclone 0.10 -> secured node -> secured Cyclone 0.10: every frame, once, in
    // order, each ROI within 2e-6 of the f64 reference (those past the lens's fold are left
    // to the Rust tests), and a secured RustDDS recorder got everything too.
    assert!(
        all.contains("received 20 encodings, 20 detections, 20 camera infos"),
        "{all}"
    );
    let checked = common::number_after(&all, "20 camera infos; ");
    assert!(checked >= 360, "{all}");
    assert!(
        all.contains(
            "/detections 20, /camera/image_raw 0, /camera/image_raw/compressed 0, /kpe/encodings 20"
        ),
        "{all}"
    );
    // Encryption observed: the marker in every secured detection is in no datagram of the
    // secured run, while the unsecured publisher's datagrams carry it in plain text.
    let secured = common::number_after(&all, "secured sniff: ");
    assert!(secured >= 100, "{all}");
    assert!(
        all.contains(&format!(
            "secured sniff: {secured} RTPS datagrams, 0 with the marker"
        )),
        "{all}"
    );
    let plain = all
        .split("unsecured sniff: ")
        .nth(1)
        .and_then(|r| r.split("datagrams, ").nth(1))
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse::<u64>().ok());
    assert!(
        plain.is_some_and(|n| n > 0),
        "the sniffer saw no plain-text marker: {all}"
    );
    for l in all.lines().filter(|l| l.contains("sniff: ")) {
        println!("{l}");
    }
    // Unsecured, and certified by another CA: nothing reaches them, and the node encoded
    // none of their 20 detections.
    assert!(all.contains("unsecured: received 0 encodings"), "{all}");
    assert!(all.contains("rogue: received 0 encodings"), "{all}");
    assert!(
        all.contains("kpe_node: 20 frames in, 20 encoded, 20 published"),
        "{all}"
    );
    all
}

#[test]
fn secured_link_down_for_5_s_repairs_every_frame() {
    // Secured Cyclone 0.10 -> secured node (reliable inputs) -> secured Cyclone 0.10, with
    // all UDP dropped for 5 s mid-stream: the frames sent during the outage are repaired
    // after it. Before RustDDS patch 0009 no frame came after the outage: Cyclone's repairs
    // are DATA_FRAGs whose payloads it encrypts one by one, and each was refused.
    let py10 = common::cyclone_010_python();
    let dir = common::temp_dir("security_link_down");
    let cmd = format!("bash {}", script("link_down.sh").display());
    let (code, out, err) = in_netns(
        &cmd,
        &[
            ("SECURE", "1"),
            ("PY", py10.as_str()),
            ("DIR", dir.to_str().expect("utf8")),
        ],
    );
    let all = format!("{out}{err}");
    assert_eq!(code, 0, "{all}");
    assert!(all.contains("outage 5."), "{all}");
    let common::Outage {
        before,
        during,
        after,
        ..
    } = common::outage_arrivals(&all);
    // The node got every frame (the repairs came through) and published each.
    assert!(
        all.contains("kpe_node: 150 frames in, 150 encoded, 150 published"),
        "{all}"
    );
    // The listener got each at most once, in order (it asserts both), checked in f64; it
    // may miss only frames the node's KEEP_LAST output replaced before every reader had
    // acknowledged them (the repaired inputs arrive in a burst), and those are counted.
    let replaced = common::number_after(&all, "input messages lost in transit, ");
    let got = before + during + after;
    assert!(got <= 150 && got + replaced >= 150, "{all}");
    assert!(before >= 20 && after >= 20, "{all}");
}

#[test]
fn secured_link_down_past_the_peers_lease_recovers() {
    // As above, but down for 15 s: past the Cyclone peers' 10 s lease, so the node expires
    // both while they (holding the node's 50 s lease) keep their sessions. RustDDS patch
    // 0014 keeps an expired participant's session until it is back: before it no frame
    // ever came after the outage. A second kpe_node process (`record`, its own enclave)
    // records the node's encodings through the same outage (node to node: neither lease
    // expires) and must hold every one the listener took. A parked participant comes back
    // with its next periodic announcement (Cyclone: every 8 s), so the stream runs 17.5 s
    // past the outage: with 7.5 s, a listener that announced itself just before recovery
    // came back after the last frame (a Cyclone trace of a failing run, 2026-12-25).
    let py10 = common::cyclone_010_python();
    let peers_py = common::python();
    let dir = common::temp_dir("security_link_down_15_s");
    let cmd = format!("bash {}", script("link_down.sh").display());
    let (code, out, err) = in_netns(
        &cmd,
        &[
            ("SECURE", "1"),
            ("OUTAGE", "15"),
            ("FRAMES", "400"),
            ("RECORD", "1"),
            ("WARM_UP", "1"),
            // The 150 frames of the outage come in a burst after it: the output history
            // holds them until both subscribers have them.
            ("OUTPUT_DEPTH", "200"),
            ("PY", py10.as_str()),
            ("PEERS_PY", peers_py.to_str().expect("utf8")),
            ("DIR", dir.to_str().expect("utf8")),
        ],
    );
    let all = format!("{out}{err}");
    assert_eq!(code, 0, "{all}");
    assert!(all.contains("outage 15."), "{all}");
    // Every frame sent before the outage, and every one from the first that arrived after
    // it on, arrived once and in order (dds_peer.py asserts it, and prints this line).
    assert!(
        all.contains("outside the outage: every one arrived"),
        "{all}"
    );
    let common::Outage { before, after, .. } = common::outage_arrivals(&all);
    assert!(before >= 50 && after >= 50, "{all}");
    // The recorder holds every frame the listener took, from its own first frame on, which
    // is one of the stream's first (frames before it are not owed to a subscription that
    // matched late).
    assert!(
        all.contains(" the listener took from it on among them"),
        "{all}"
    );
    assert!(
        common::number_after(&all, "once each, from frame ") < 20,
        "{all}"
    );
}

#[test]
fn secured_replay_node_and_record_deliver_every_frame() {
    // replay --publish ros2 --publish-inputs -> run -> record, each in its own enclave,
    // Enforce, all RustDDS: every input message recorded, and an encoding of every
    // calibrated frame, each ROI within 2e-6 of the f64 reference (check_replay.py).
    let dir = common::temp_dir("security_chain");
    let cmd = format!("bash {}", script("secure_chain.sh").display());
    let (code, out, err) = in_netns(&cmd, &[("DIR", dir.to_str().expect("utf8"))]);
    let all = format!("{out}{err}");
    assert_eq!(code, 0, "{all}");
    assert!(
        all.contains("kpe_node: 12 frames in, 10 encoded, 10 published"),
        "{all}"
    );
    assert!(
        all.contains(
            "(/camera/camera_info 12, /detections 12, /camera/image_raw 0, /camera/image_raw/compressed 0, /kpe/encodings 10)"
        ),
        "{all}"
    );
    assert!(all.contains("ok 10 frames"), "{all}");
}

#[test]
fn with_security_forged_fragments_never_reach_a_reader() {
    let dir = common::temp_dir("security_datafrag");
    let cmd = format!("bash {}", script("datafrag_secured.sh").display());
    let (code, out, err) = in_netns(&cmd, &[("DIR", dir.to_str().expect("utf8"))]);
    let all = format!("{out}{err}");
    assert_eq!(code, 0, "{all}");
    // 100 forged writers x 40 reader ids, to 32 ports of which the node has 2: every one
    // the node received was dropped as unprotected ...
    assert!(all.contains("sent 128000 datagrams"), "{all}");
    assert_eq!(
        common::number_after(&all, "dropped unprotected: "),
        8000,
        "{all}"
    );
    // ... so none reached the fragment assembler.
    assert_eq!(
        common::number_after(&all, "refused fragmented: "),
        0,
        "{all}"
    );
}
