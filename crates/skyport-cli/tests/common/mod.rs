//! What every CLI test needs: run the `skyport` binary, a scratch folder, and checks of how a
//! run ended (success, or refusal with a clear message and no panic), of images and of EXR
//! header attributes.
#![allow(dead_code)] // each test file uses its own share of these

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `skyport` with `args` to the end.
pub fn skyport(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skyport")).args(args).output().expect("the skyport binary runs")
}

/// An empty folder for one test: `<tmp>/skyport-<test file>-<pid>-<name>`.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skyport-{}-{}-{name}", env!("CARGO_CRATE_NAME"), std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `path` as the `&str` a command line takes.
pub fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Asserts that the run succeeded; returns its stderr.
pub fn ok(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "failed ({:?}):\n{stderr}", out.status.code());
    stderr
}

/// Asserts that the run succeeded; returns its stdout.
pub fn ok_stdout(out: &Output) -> String {
    ok(out);
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Asserts exit code 1, no panic, and a stderr that mentions every `needle`.
pub fn refused(out: &Output, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "expected exit code 1, stderr:\n{stderr}");
    assert!(!stderr.contains("panicked"), "panicked:\n{stderr}");
    for n in needles {
        assert!(stderr.contains(n), "stderr lacks '{n}':\n{stderr}");
    }
}

/// The pixels of an image (EXR, PNG, any format `compare` reads).
pub fn pixels(path: &Path) -> Vec<skyport::Rgb> {
    skyport::image_io::read_rgb(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display())).2
}

/// Width and height of an image.
pub fn size(path: &Path) -> (u32, u32) {
    let (w, h, _) = skyport::image_io::read_rgb(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    (w, h)
}

/// The EXR header attribute `name` of `path`.
pub fn attribute(path: &Path, name: &str) -> String {
    let attributes = skyport::image_io::read_exr_attributes(path).unwrap();
    attributes.into_iter().find(|(k, _)| k == name).unwrap_or_else(|| panic!("{} has no {name}", path.display())).1
}
