//! The Debian packages some peers need (Fast DDS 2.9, Cyclone DDS 0.10 with its security
//! plugins, nftables, iproute2), provisioned by the tests themselves as the Python peers are:
//! once, under a file lock, announced in one line, when this process may install them (root
//! or passwordless sudo, and apt-get present). Otherwise the test fails with one line that
//! names the exact install command, so a new user knows what to run.

use std::io::Write;
use std::os::fd::AsRawFd;
use std::path::PathBuf;
use std::process::{Command, Stdio};

/// Makes sure every package of `packages` is installed, for `why` (said in the messages).
pub fn require_debian_packages(packages: &[&str], why: &str) {
    if !has_dpkg() || missing(packages).is_empty() {
        return;
    }
    let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    std::fs::create_dir_all(&root).expect("target/tmp");
    let lock = std::fs::File::create(root.join("debian-packages.lock")).expect("lock file");
    // SAFETY: flock on a file descriptor this function owns; released when `lock` closes.
    let locked = unsafe { libc::flock(lock.as_raw_fd(), libc::LOCK_EX) };
    assert_eq!(locked, 0, "flock: {}", std::io::Error::last_os_error());
    let missing = missing(packages);
    if missing.is_empty() {
        return;
    }
    let list = missing.join(" ");
    let Some(sudo) = installer() else {
        panic!(
            "{why} needs Debian packages that are not installed: run `sudo apt-get install -y {list}`"
        );
    };
    // Straight to stderr, past the test harness's capture: the one line a user sees.
    let _ = writeln!(
        std::io::stderr(),
        "kpe_node tests: installing Debian packages for {why} once: {list}"
    );
    let apt = |args: &[&str]| {
        let mut cmd = Command::new(if sudo { "sudo" } else { "apt-get" });
        if sudo {
            cmd.args(["-n", "apt-get"]);
        }
        let out = cmd
            .args(args)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .stdin(Stdio::null())
            .output()
            .unwrap_or_else(|e| panic!("apt-get: {e}"));
        assert!(
            out.status.success(),
            "installing {list} for {why} failed (apt-get {}):\n{}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr)
        );
    };
    apt(&["update", "-qq"]);
    let mut install = vec!["install", "-y", "-qq", "--no-install-recommends"];
    install.extend(missing.iter().map(String::as_str));
    apt(&install);
    let still = self::missing(packages);
    assert!(
        still.is_empty(),
        "{} still missing after apt-get install",
        still.join(" ")
    );
}

fn has_dpkg() -> bool {
    quiet("dpkg-query", &["--version"])
}

fn missing(packages: &[&str]) -> Vec<String> {
    packages
        .iter()
        .filter(|p| {
            let out = Command::new("dpkg-query")
                .args(["-W", "-f=${Status}", p])
                .stderr(Stdio::null())
                .output();
            !out.is_ok_and(|o| String::from_utf8_lossy(&o.stdout).ends_with(" installed"))
        })
        .map(|p| p.to_string())
        .collect()
}

/// `Some(false)`: install as this user (root); `Some(true)`: through passwordless sudo;
/// `None`: this process may not install.
fn installer() -> Option<bool> {
    if !quiet("apt-get", &["--version"]) {
        return None;
    }
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } == 0 {
        return Some(false);
    }
    quiet("sudo", &["-n", "true"]).then_some(true)
}

fn quiet(program: &str, args: &[&str]) -> bool {
    Command::new(program)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// What the private network namespace, the faults made in it and the keystores need.
pub const NETNS_PACKAGES: &[&str] = &["iproute2", "util-linux", "nftables", "openssl"];
/// Debian's Cyclone DDS 0.10 with its security plugins, and what its Python binding builds with.
pub const CYCLONE_010_PACKAGES: &[&str] = &["cyclonedds-dev", "libddsc0debian", "python3-dev"];
/// Debian's Fast DDS 2.9 (rmw_fastrtps_cpp's DDS) and the compiler for the peer.
pub const FASTDDS_PACKAGES: &[&str] = &["libfastrtps-dev", "g++"];
/// What `python3 -m venv` needs on Debian.
pub const VENV_PACKAGES: &[&str] = &["python3-venv"];
