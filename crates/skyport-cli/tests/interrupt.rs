//! Ctrl-C (SIGINT) and SIGTERM: the first finishes the rows in flight, writes the image so far
//! (its samples per pixel in the EXR header) and the checkpoint, and exits with 130; resuming
//! that checkpoint gives the uninterrupted image bit for bit. A second signal exits at once
//! with 131.
#![cfg(unix)]

mod common;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{ok, pixels, scratch};

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_skyport")).args(args).stderr(Stdio::piped()).spawn().expect("the skyport binary runs")
}

fn signal(child: &Child, name: &str) {
    let status = Command::new("kill").args([&format!("-{name}"), &child.id().to_string()]).status().unwrap();
    assert!(status.success(), "kill -{name} failed");
}

/// Waits until `path` exists (the render is under way), at most 60 s.
fn wait_for(path: &Path) {
    let start = Instant::now();
    while !path.exists() {
        assert!(start.elapsed() < Duration::from_secs(60), "{} never appeared", path.display());
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Exit code and stderr, waiting at most `limit`.
fn finish(mut child: Child, limit: Duration) -> (Option<i32>, String) {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut stderr = String::new();
            std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
            return (status.code(), stderr);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("skyport did not exit within {limit:?} of the signal");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The EXR header attribute `name` of `path`, a number.
fn attribute(path: &Path, name: &str) -> u32 {
    common::attribute(path, name).parse().unwrap()
}

const SPP: &str = "2500";

fn demo(dir: &Path, output: &str, extra: &[&str]) -> Vec<String> {
    let base = ["render", "--demo", "--width", "16", "--height", "12", "--seed", "4", "--spp", SPP, "--quiet", "-o"];
    let mut args: Vec<String> = base.iter().map(|s| s.to_string()).collect();
    args.push(dir.join(output).to_str().unwrap().to_string());
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

#[test]
fn sigint_writes_the_image_so_far_and_resuming_it_equals_the_uninterrupted_render() {
    let dir = scratch("sigint");
    let ck = dir.join("ck.state");
    let args = demo(&dir, "cut.exr", &["--checkpoint", ck.to_str().unwrap(), "--checkpoint-interval", "200ms"]);
    let child = spawn(&args.iter().map(String::as_str).collect::<Vec<_>>());
    wait_for(&ck);
    signal(&child, "INT");
    let (code, stderr) = finish(child, Duration::from_secs(30));
    assert_eq!(code, Some(130), "an interrupted render exits with 130:\n{stderr}");
    assert!(stderr.contains("interrupted") && stderr.contains("--resume"), "{stderr}");
    let cut = dir.join("cut.exr");
    assert!(cut.exists() && dir.join("cut.png").exists(), "the image so far is written");
    let (lo, hi) = (attribute(&cut, "skyport.spp"), attribute(&cut, "skyport.spp_max"));
    let total: u32 = SPP.parse().unwrap();
    assert!(1 <= lo && lo <= hi && hi < total, "header sample counts {lo}..{hi} of {total}");

    // Resume to the end; render the same without interruption; compare bit for bit.
    let args = demo(&dir, "resumed.exr", &["--resume", ck.to_str().unwrap()]);
    ok(&Command::new(env!("CARGO_BIN_EXE_skyport")).args(&args).output().unwrap());
    let args = demo(&dir, "full.exr", &[]);
    ok(&Command::new(env!("CARGO_BIN_EXE_skyport")).args(&args).output().unwrap());
    assert_eq!(pixels(&dir.join("resumed.exr")), pixels(&dir.join("full.exr")), "resumed after SIGINT != uninterrupted");
    assert_eq!(attribute(&dir.join("resumed.exr"), "skyport.spp"), total);
}

#[test]
fn sigterm_is_an_interruption_too() {
    let dir = scratch("sigterm");
    let ck = dir.join("ck.state");
    let args = demo(&dir, "cut.exr", &["--checkpoint", ck.to_str().unwrap(), "--checkpoint-interval", "100ms"]);
    let child = spawn(&args.iter().map(String::as_str).collect::<Vec<_>>());
    wait_for(&ck);
    signal(&child, "TERM");
    let (code, stderr) = finish(child, Duration::from_secs(30));
    assert_eq!(code, Some(130), "{stderr}");
    assert!(attribute(&dir.join("cut.exr"), "skyport.spp") >= 1);
}

#[test]
fn a_second_sigint_exits_at_once() {
    // One wide row: every chunk of passes is a single row of about half a second, so the
    // rows in flight after the first signal take long enough for the second to overtake them.
    let dir = scratch("twice");
    for attempt in 0..3 {
        let ck = dir.join(format!("ck{attempt}.state"));
        let out = format!("cut{attempt}.exr");
        let base = ["render", "--demo", "--width", "4096", "--height", "1", "--spp", "100000", "--quiet", "--checkpoint-interval", "1s"];
        let mut args: Vec<String> = base.iter().map(|s| s.to_string()).collect();
        args.extend(["--checkpoint".into(), ck.to_str().unwrap().into(), "-o".into(), dir.join(&out).to_str().unwrap().into()]);
        let mut child = spawn(&args.iter().map(String::as_str).collect::<Vec<_>>());
        wait_for(&ck);
        signal(&child, "INT");
        std::thread::sleep(Duration::from_millis(20));
        if child.try_wait().unwrap().is_some() {
            continue; // the rows in flight were done before the second signal: try again
        }
        signal(&child, "INT");
        let sent = Instant::now();
        let (code, stderr) = finish(child, Duration::from_secs(30));
        if code == Some(130) {
            continue; // it finished the rows in flight just before the second signal landed
        }
        assert_eq!(code, Some(131), "a second signal exits with 131:\n{stderr}");
        assert!(sent.elapsed() < Duration::from_millis(300), "took {:?} to exit", sent.elapsed());
        assert!(stderr.contains("interrupted again"), "{stderr}");
        return;
    }
    panic!("in three attempts the render never was still running when the second signal came");
}
