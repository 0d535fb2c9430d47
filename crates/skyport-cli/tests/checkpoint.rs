//! `render --checkpoint FILE` / `--resume FILE`: a render stopped early and resumed from its
//! checkpoint equals the uninterrupted render bit for bit; a checkpoint of other settings, or
//! a corrupt one, is refused with a clear message.

mod common;

use std::process::Output;

use common::{attribute, ok, pixels, refused, scratch, skyport};

const DEMO: [&str; 9] = ["render", "--demo", "--width", "24", "--height", "16", "--seed", "2", "--quiet"];

fn render(extra: &[&str]) -> Output {
    skyport(&[&DEMO[..], extra].concat())
}

#[test]
fn a_resumed_render_equals_the_uninterrupted_one_bit_for_bit() {
    let dir = scratch("resume");
    let p = |n: &str| dir.join(n).to_str().unwrap().to_string();
    ok(&render(&["--spp", "24", "-o", &p("full.exr")]));
    // Stopped early: a time limit ends it after whole passes, with its checkpoint saved.
    ok(&render(&["--spp", "24", "--time-limit", "1ms", "--checkpoint", &p("ck.state"), "-o", &p("part.exr")]));
    let part: u32 = attribute(&dir.join("part.exr"), "skyport.spp").parse().unwrap();
    assert!((1..24).contains(&part), "the partial render has {part} spp");
    assert_ne!(pixels(&dir.join("part.exr")), pixels(&dir.join("full.exr")));
    let stderr = ok(&render(&["--spp", "24", "--resume", &p("ck.state"), "-o", &p("resumed.exr")]));
    assert!(stderr.contains(&format!("resuming {}: {part} of 24 spp done", p("ck.state"))), "{stderr}");
    assert_eq!(pixels(&dir.join("resumed.exr")), pixels(&dir.join("full.exr")), "resumed != uninterrupted");
    assert_eq!(attribute(&dir.join("resumed.exr"), "skyport.spp"), "24");
    // Resuming a finished checkpoint renders nothing more and gives the same image again.
    ok(&render(&["--spp", "24", "--resume", &p("ck.state"), "-o", &p("again.exr")]));
    assert_eq!(pixels(&dir.join("again.exr")), pixels(&dir.join("full.exr")));
}

#[test]
fn checkpoints_of_other_settings_or_corrupt_ones_are_refused() {
    let dir = scratch("refuse");
    let p = |n: &str| dir.join(n).to_str().unwrap().to_string();
    ok(&render(&["--spp", "8", "--time-limit", "1ms", "--checkpoint", &p("ck.state"), "-o", &p("a.exr")]));
    let other_seed = skyport(&["render", "--demo", "--width", "24", "--height", "16", "--seed", "3", "--quiet", "--spp", "8", "--resume", &p("ck.state"), "-o", &p("b.exr")]);
    refused(&other_seed, &["seed was '2', now '3'"]);
    refused(&render(&["--spp", "9", "--resume", &p("ck.state"), "-o", &p("b.exr")]), &["spp_total was '8', now '9'"]);
    let other_size = skyport(&["render", "--demo", "--width", "16", "--height", "16", "--seed", "2", "--quiet", "--spp", "8", "--resume", &p("ck.state"), "-o", &p("b.exr")]);
    refused(&other_size, &["size was '24x16', now '16x16'"]);
    let mut bytes = std::fs::read(dir.join("ck.state")).unwrap();
    bytes.truncate(bytes.len() - 10);
    std::fs::write(dir.join("cut.state"), &bytes).unwrap();
    refused(&render(&["--spp", "8", "--resume", &p("cut.state"), "-o", &p("b.exr")]), &["is not a skyport state file"]);
    std::fs::write(dir.join("junk.state"), b"hello").unwrap();
    refused(&render(&["--spp", "8", "--resume", &p("junk.state"), "-o", &p("b.exr")]), &["is not a skyport state file"]);
    // A checkpoint that does not exist yet: start from the first sample (and save it there).
    let stderr = ok(&render(&["--spp", "2", "--resume", &p("new.state"), "-o", &p("c.exr")]));
    assert!(stderr.contains("starting from the first sample"), "{stderr}");
    assert!(dir.join("new.state").exists());
    // The checkpoint was replaced atomically: no temporary files are left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&dir).unwrap().filter_map(|e| e.ok()).filter(|e| e.file_name().to_string_lossy().ends_with(".tmp")).collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}
