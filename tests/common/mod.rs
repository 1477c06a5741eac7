//! Shared helpers of the integration tests: sample messages and the Python peers.

#![allow(dead_code)]

mod system_packages;
pub mod type_defs;
pub use system_packages::*;

use std::io::Write;
use std::os::fd::AsRawFd;
use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

use kpe_node::msgs::builtin_interfaces::Time;
use kpe_node::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use kpe_node::msgs::geometry_msgs::{Point, Pose, PoseWithCovariance, Quaternion};
use kpe_node::msgs::kpe_msgs::{RoiEncoding, RoiEncodingArray};
use kpe_node::msgs::sensor_msgs::{CameraInfo, Image, RegionOfInterest};
use kpe_node::msgs::std_msgs::Header;
use kpe_node::msgs::vision_msgs::*;

pub fn header(frame: &str) -> Header {
    Header {
        stamp: Time {
            sec: 1_700_000_123,
            nanosec: 456_789_012,
        },
        frame_id: frame.into(),
    }
}

pub fn camera_info() -> CameraInfo {
    CameraInfo {
        header: header("cam0_optical"),
        height: 375,
        width: 1242,
        distortion_model: "plumb_bob".into(),
        d: vec![
            -0.3691481,
            0.1968681,
            0.001353473,
            0.0005677587,
            -0.06770705,
        ],
        k: [
            721.5377, 0.0, 609.5593, 0.0, 721.5377, 172.854, 0.0, 0.0, 1.0,
        ],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [
            721.5377,
            0.0,
            609.5593,
            44.85728,
            0.0,
            721.5377,
            172.854,
            0.2163791,
            0.0,
            0.0,
            1.0,
            0.002745884,
        ],
        binning_x: 2,
        binning_y: 1,
        roi: RegionOfInterest {
            x_offset: 10,
            y_offset: 20,
            height: 300,
            width: 1000,
            do_rectify: true,
        },
    }
}

pub fn image() -> Image {
    Image {
        header: header("cam0"),
        height: 2,
        width: 3,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: 9,
        data: (0..18).map(|i| (i * 37 % 256) as u8).collect(),
    }
}

pub fn detection(i: u32) -> Detection2D {
    Detection2D {
        header: header("cam0"),
        results: vec![ObjectHypothesisWithPose {
            hypothesis: ObjectHypothesis {
                class_id: format!("car_{i}"),
                score: 0.875 - f64::from(i) / 1024.0,
            },
            pose: PoseWithCovariance {
                pose: Pose {
                    position: Point {
                        x: 1.5,
                        y: -2.25,
                        z: 10.0 / 3.0,
                    },
                    orientation: Quaternion {
                        x: 0.0,
                        y: 0.0,
                        z: 0.38268343236508984,
                        w: 0.9238795325112867,
                    },
                },
                covariance: std::array::from_fn(|k| k as f64 * 0.125),
            },
        }],
        bbox: BoundingBox2D {
            center: Pose2D {
                position: Point2D {
                    x: 200.0 + f64::from(i),
                    y: 125.5,
                },
                theta: 0.1 * f64::from(i),
            },
            size_x: 200.0,
            size_y: 150.0,
        },
        id: if i == 0 {
            String::new()
        } else {
            format!("track-{i}")
        },
    }
}

pub fn detections() -> Detection2DArray {
    Detection2DArray {
        header: header("cam0"),
        detections: (0..3).map(detection).collect(),
    }
}

pub fn roi_encoding() -> RoiEncoding {
    RoiEncoding {
        id: "track-7 ünïcødé".into(),
        x_min: 100.0,
        y_min: 50.0,
        x_max: 300.25,
        y_max: 200.0 / 3.0 + 100.0,
        clipped: true,
        angles: (0..10).map(|i| -0.6 + 0.13 * i as f32).collect(),
        sparse: (0..80).map(|i| (i as f32 * 0.37).sin()).collect(),
        dense_channels: 4,
        dense_height: 2,
        dense_width: 3,
        dense: (0..24).map(|i| (i as f32 * 0.11).cos()).collect(),
        crop: image(),
    }
}

pub fn roi_array() -> RoiEncodingArray {
    let mut second = roi_encoding();
    second.id = "1".into();
    second.clipped = false;
    second.dense.clear();
    (
        second.dense_channels,
        second.dense_height,
        second.dense_width,
    ) = (0, 0, 0);
    second.crop = Image::default();
    RoiEncodingArray {
        header: header("cam0"),
        image_width: 1242,
        image_height: 375,
        fx: 721.5377,
        fy: 721.5377,
        cx: 609.5593,
        cy: 172.854,
        distortion_model: "".into(),
        encoding: "kpe".into(),
        dense_layout: "chw".into(),
        num_frequencies: 4,
        rois: vec![roi_encoding(), second],
    }
}

pub fn diagnostics() -> DiagnosticArray {
    DiagnosticArray {
        header: header(""),
        status: vec![DiagnosticStatus {
            level: DiagnosticStatus::WARN,
            name: "kpe_encoder: frames".into(),
            message: "camera info missing".into(),
            hardware_id: "cam0".into(),
            values: vec![
                KeyValue {
                    key: "frames_in".into(),
                    value: "42".into(),
                },
                KeyValue {
                    key: "skipped_no_camera_info".into(),
                    value: "3".into(),
                },
            ],
        }],
    }
}

/// The Python interpreter with the peer packages: `KPE_PYTHON` when set, else a venv the
/// tests make themselves, once, in `target/tmp/python-peers` from `tests/requirements.txt`
/// (under a file lock, so test binaries running in parallel share one). It is remade when
/// the requirements change.
pub fn python() -> PathBuf {
    static PYTHON: OnceLock<PathBuf> = OnceLock::new();
    PYTHON
        .get_or_init(|| match std::env::var("KPE_PYTHON") {
            Ok(p) => PathBuf::from(p),
            Err(_) => provision_venv("python-peers", "tests/requirements.txt"),
        })
        .clone()
}

/// The venv of the Python package's own suite (`python/tests/requirements.txt`: pytest, Ray,
/// the MCAP decoders), apart from the peers' so that neither's packages can affect the other.
pub fn python_package_venv() -> PathBuf {
    provision_venv("python-package", "python/tests/requirements.txt")
}

/// A venv `target/tmp/NAME` with the packages of `requirements` (relative to the crate).
fn provision_venv(name: &str, requirements: &str) -> PathBuf {
    let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let dir = root.join(name);
    let python = dir.join("bin/python");
    let stamp = dir.join("installed-requirements.txt");
    let requirements = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(requirements);
    let wanted = std::fs::read_to_string(&requirements)
        .unwrap_or_else(|e| panic!("{}: {e}", requirements.display()));
    let ready = || std::fs::read_to_string(&stamp).is_ok_and(|s| s == wanted) && python.exists();
    if ready() {
        return python;
    }
    std::fs::create_dir_all(&root).expect("target/tmp");
    let lock = std::fs::File::create(root.join(format!("{name}.lock"))).expect("lock file");
    // SAFETY: flock on a file descriptor this function owns; released when `lock` closes.
    let locked = unsafe { libc::flock(lock.as_raw_fd(), libc::LOCK_EX) };
    assert_eq!(locked, 0, "flock: {}", std::io::Error::last_os_error());
    if ready() {
        return python;
    }
    // Straight to stderr, past the test harness's capture: the one line a user sees.
    let _ = writeln!(
        std::io::stderr(),
        "kpe_node tests: installing {} into {} once",
        requirements.display(),
        dir.display()
    );
    let _ = std::fs::remove_file(&stamp);
    if !python.exists() {
        if !Command::new("python3")
            .args(["-c", "import venv, ensurepip"])
            .status()
            .is_ok_and(|s| s.success())
        {
            require_debian_packages(VENV_PACKAGES, "the Python peers' venv");
        }
        run_setup(Command::new("python3").args(["-m", "venv"]).arg(&dir));
    }
    run_setup(
        Command::new(&python)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
                "-r",
            ])
            .arg(&requirements),
    );
    std::fs::write(&stamp, &wanted).expect("write the venv's stamp");
    python
}

fn run_setup(cmd: &mut Command) {
    let out = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "setting up the Python peers failed: {cmd:?}\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Runs `tests/peers/<script>` with arguments; panics with its output unless it succeeds.
pub fn run_peer(script: &str, args: &[&str]) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/peers")
        .join(script);
    let out = Command::new(python())
        .arg(&path)
        .args(args)
        .output()
        .expect("start python");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{script} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// Runs the `kpe_node` binary: `(exit code, stdout, stderr)`.
pub fn kpe(args: &[&str]) -> (i32, String, String) {
    run_binary(env!("CARGO_BIN_EXE_kpe_node"), args)
}

/// Runs the developers' `kpe_bench` binary: `(exit code, stdout, stderr)`.
pub fn kpe_bench(args: &[&str]) -> (i32, String, String) {
    run_binary(env!("CARGO_BIN_EXE_kpe_bench"), args)
}

fn run_binary(path: &str, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(path)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("run {path}: {e}"));
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A fresh temporary directory for one test, removed when the test passes and kept when it
/// fails (its logs and files are what one looks at then). Named after the test and the
/// process, so a failed run's folder is easy to find.
pub fn temp_dir(name: &str) -> TempDir {
    let d = std::env::temp_dir().join(format!("kpe_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    TempDir(d)
}

/// See [`temp_dir`]; derefs to its path.
pub struct TempDir(PathBuf);

impl std::ops::Deref for TempDir {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl AsRef<std::path::Path> for TempDir {
    fn as_ref(&self) -> &std::path::Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for TempDir {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept for a look: {}", self.0.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// The 0.10 Python binding on Debian's Cyclone DDS 0.10, made once into target/tmp.
pub fn cyclone_010_python() -> String {
    require_debian_packages(CYCLONE_010_PACKAGES, "the Cyclone DDS 0.10 peer");
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("python-cyclonedds-0.10");
    let out = Command::new("bash")
        .arg(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/scripts/cyclone010_venv.sh"))
        .arg(&dir)
        .output()
        .expect("run cyclone010_venv.sh");
    assert!(
        out.status.success(),
        "the Cyclone DDS 0.10 peer could not be set up:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

/// Runs `tests/scripts/NAME` inside the private network namespace (`netns.sh`) with the
/// node's binary as `KPE`, the peers' Python as `PY`, and `env`: `(success, stdout + stderr)`.
pub fn in_netns(name: &str, env: &[(&str, &str)]) -> (bool, String) {
    require_debian_packages(NETNS_PACKAGES, "the private network namespace");
    let scripts = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/scripts");
    let out = Command::new("bash")
        .arg(scripts.join("netns.sh"))
        .arg("bash")
        .arg(scripts.join(name))
        .env("KPE", env!("CARGO_BIN_EXE_kpe_node"))
        .env("PY", python())
        .envs(env.iter().copied())
        .output()
        .expect("run the namespace script");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.success(), text)
}

/// The Fast DDS peer (tests/peers/fastdds_peer.cpp) built with g++ against Debian's
/// libfastrtps-dev (Fast DDS 2.9), into target/tmp.
pub fn fastdds_peer() -> String {
    require_debian_packages(FASTDDS_PACKAGES, "the Fast DDS peer");
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/peers/fastdds_peer.cpp");
    let bin = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fastdds_peer");
    let out = Command::new("g++")
        .args(["-std=c++17", "-O1", "-o"])
        .arg(&bin)
        .arg(&src)
        .args(["-lfastrtps", "-lfastcdr"])
        .output()
        .expect("run g++ (the Fast DDS peer needs g++ and libfastrtps-dev)");
    assert!(
        out.status.success(),
        "the Fast DDS peer did not build (libfastrtps-dev?):\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    bin.to_string_lossy().into_owned()
}

/// The line a peer prints to say which DDS stack and version it ran (`peer: ...`).
pub fn peer_line(text: &str) -> &str {
    text.lines().find(|l| l.starts_with("peer:")).unwrap_or("")
}

/// What `dds_peer.py arrivals` printed about a link outage: frames that arrived before,
/// during and after it, and how many seconds after it the first one came (None: never).
pub struct Outage {
    pub before: u64,
    pub during: u64,
    pub after: u64,
    pub first_after_s: Option<f64>,
}

pub fn outage_arrivals(text: &str) -> Outage {
    Outage {
        before: number_after(text, " s: "),
        during: number_after(text, " frames before, "),
        after: number_after(text, " during, "),
        first_after_s: text
            .split("first after recovery in ")
            .nth(1)
            .and_then(|r| r.split_whitespace().next())
            .and_then(|s| s.parse::<f64>().ok()),
    }
}

/// The number right after `key` in `text`; panics (naming both) when there is none.
pub fn number_after(text: &str, key: &str) -> u64 {
    text.split(key)
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.trim_end_matches(';').parse().ok())
        .unwrap_or_else(|| panic!("no number after {key:?} in {text}"))
}
