//! Saved renders in progress: the one state format of `skyport render --checkpoint/--resume`,
//! `render --pass` (whose state `skyport merge` reads for a bit-exact merge) and `skyport
//! reference`.
//!
//! A state file is a short text header naming everything that determines the image, then the
//! exact per-pixel sums (`AccumulationImage::to_bytes`):
//!
//! ```text
//! skyport state 2
//! scene=/abs/path/scene.xml      (one key=value line per setting, escaped with escape_default)
//! seed=0
//! ...
//! first=0                        (the first sample index of the render)
//! end
//! <binary sums>
//! ```
//!
//! A pixel holding `n` samples holds those of indices `first .. first + n`; an interrupted
//! render may leave some pixels one pass ahead of others, which continuing evens out. Files
//! are replaced atomically (a temporary file renamed over the old one), so a crash or a second
//! Ctrl-C while saving leaves the previous state intact.
//!
//! [`render_checkpointed`] is the render loop of `skyport render`: chunks of whole passes
//! (about half a second each), a checkpoint whenever the interval has passed, and a stop
//! after the rows in flight when interrupted.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context, Result};
use skyport::film::AccumulationImage;
use skyport::image_io::write_atomically;
use skyport::render::{render_samples, Progress, RenderSettings, RenderStats};
use skyport::scene::Scene;

/// First line of a state file.
const STATE_MAGIC: &str = "skyport state 2";
/// The line that ends the text header.
const HEADER_END: &[u8] = b"\nend\n";

/// A render in progress: what determines its image, where its samples start, and the sums.
#[derive(Clone, Debug)]
pub struct State {
    /// `(key, value)` pairs that determine the image; as read from a file they are escaped
    /// (`str::escape_default`), see [`State::check_identity`].
    pub identity: Vec<(String, String)>,
    /// The first sample index of every pixel.
    pub first: u32,
    /// The sums of every pixel.
    pub acc: AccumulationImage,
}

/// The state file beside an output image: `<output>.state`.
pub fn state_path(output: &Path) -> PathBuf {
    let mut name = output.as_os_str().to_owned();
    name.push(".state");
    PathBuf::from(name)
}

/// Whether `bytes` start like a state file.
pub fn is_state(bytes: &[u8]) -> bool {
    bytes.starts_with(STATE_MAGIC.as_bytes()) && bytes.get(STATE_MAGIC.len()) == Some(&b'\n')
}

impl State {
    /// A state with no samples yet.
    pub fn new(identity: Vec<(String, String)>, first: u32, width: u32, height: u32) -> Self {
        Self { identity, first, acc: AccumulationImage::new(width, height) }
    }

    /// The file's bytes: the magic line, `key=value` lines, `first=N`, `end`, then the sums.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut text = format!("{STATE_MAGIC}\n");
        for (k, v) in &self.identity {
            text.push_str(&format!("{k}={}\n", v.escape_default()));
        }
        text.push_str(&format!("first={}\nend\n", self.first));
        let mut bytes = text.into_bytes();
        bytes.extend(self.acc.to_bytes());
        bytes
    }

    /// Writes the state to `path` atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        let bytes = self.to_bytes();
        write_atomically(path, |tmp| std::fs::write(tmp, &bytes).with_context(|| format!("cannot write {}", tmp.display())))
    }

    /// Reads a state file; `None` when there is none. `kind` names it in errors ("`path` is
    /// not a skyport `kind`: why"), e.g. "state file" or "reference state".
    pub fn load(path: &Path, kind: &str) -> Result<Option<State>> {
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
        };
        Self::from_bytes(&bytes).map(Some).map_err(|why| anyhow!("{} is not a skyport {kind}: {why}", path.display()))
    }

    /// Parses what [`State::to_bytes`] wrote; the error says what is wrong.
    pub fn from_bytes(bytes: &[u8]) -> Result<State, String> {
        let end = bytes.windows(HEADER_END.len()).position(|w| w == HEADER_END).ok_or("no header end")?;
        let header = std::str::from_utf8(&bytes[..end]).map_err(|_| "the header is not text")?;
        let mut lines = header.lines();
        if lines.next() != Some(STATE_MAGIC) {
            return Err(format!("unknown format (expected '{STATE_MAGIC}')"));
        }
        let mut identity = Vec::new();
        let mut first = None;
        for line in lines {
            let (k, v) = line.split_once('=').ok_or("a header line without '='")?;
            if k == "first" {
                first = Some(v.parse::<u32>().map_err(|_| "a bad first sample index")?);
            } else {
                identity.push((k.to_string(), v.to_string()));
            }
        }
        let first = first.ok_or("no first sample index")?;
        let acc = AccumulationImage::from_bytes(&bytes[end + HEADER_END.len()..]).map_err(|e| e.to_string())?;
        let (_, most) = acc.sample_counts();
        if first.checked_add(most).is_none() {
            return Err(format!("samples {first}.. and {most} more exceed the sample indices"));
        }
        Ok(State { identity, first, acc })
    }

    /// The value of `key` (escaped, as stored).
    pub fn get(&self, key: &str) -> Option<&str> {
        self.identity.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    /// Checks that the state (read from `path`) was made with the `wanted` settings (raw
    /// values, compared escaped as stored); the error lists every difference. A key the state
    /// lacks matches an option not given (`scene` or empty): states of `skyport reference`
    /// from before it took `--env`, `--camera`, `--portal` and `--max-depth` continue.
    pub fn check_identity(&self, path: &Path, wanted: &[(String, String)]) -> Result<()> {
        let diffs: Vec<String> = wanted
            .iter()
            .map(|(k, v)| (k, v.escape_default().to_string()))
            .filter(|(k, v)| match self.get(k) {
                Some(saved) => saved != v,
                None => !(v.is_empty() || v == "scene"),
            })
            .map(|(k, v)| format!("{k} was '{}', now '{v}'", self.get(k).unwrap_or("")))
            .collect();
        if !diffs.is_empty() {
            bail!("{} was made with other settings ({}): use the same options to continue", path.display(), diffs.join("; "));
        }
        Ok(())
    }
}

/// How a checkpointed render runs: which samples, for how long, where to save.
pub struct Plan<'a> {
    /// The sample indices the render covers (a pixel holds the first `count` of them).
    pub samples: std::ops::Range<u32>,
    /// Stop before the first chunk of one pass predicted to end past this (`--time-limit`:
    /// whole 1-spp passes, as `render_for` does).
    pub time_limit: Option<Duration>,
    /// Save the state here, every `interval`, at the end and when interrupted.
    pub checkpoint: Option<(&'a Path, Duration)>,
    /// Set by the first Ctrl-C / SIGTERM.
    pub cancel: &'a AtomicBool,
}

/// What a checkpointed render did.
pub struct Outcome {
    /// Stats of the samples rendered in this run.
    pub stats: RenderStats,
    /// Whether it stopped early because of a signal.
    pub interrupted: bool,
    /// Checkpoints written (the last one included).
    pub checkpoints: u32,
}

/// What renders the samples of a chunk: the CPU, or the GPU backend (`--backend gpu`).
pub trait Backend {
    /// Adds to every pixel of `acc` its samples after those it holds, up to `samples.end`
    /// (each pixel from `samples.start + held`), as `skyport::render::render_samples`.
    fn render(&mut self, samples: Range<u32>, acc: &mut AccumulationImage, cancel: &AtomicBool, progress: &dyn Progress) -> Result<RenderStats>;
}

/// The CPU renderer (`skyport::render::render_samples`).
pub struct CpuBackend<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// How it is rendered.
    pub settings: &'a RenderSettings,
}

impl Backend for CpuBackend<'_> {
    fn render(&mut self, samples: Range<u32>, acc: &mut AccumulationImage, cancel: &AtomicBool, progress: &dyn Progress) -> Result<RenderStats> {
        Ok(render_samples(self.scene, self.settings, samples, acc, cancel, progress)?)
    }
}

/// Longest a chunk of passes is meant to take: the granularity of checkpoints and of the
/// progress bar (an interruption stops sooner, after the rows in flight).
const CHUNK_TIME: Duration = Duration::from_millis(500);

/// Renders `state` up to `plan.samples.end` samples per pixel in chunks of whole passes (each
/// pixel's samples in index order, so the image does not depend on the chunking), saving
/// checkpoints as planned, until done, out of time, or interrupted.
pub fn render_checkpointed<'p>(
    backend: &mut dyn Backend,
    state: &mut State,
    plan: &Plan,
    progress: &dyn Fn(u32) -> Box<dyn Progress + 'p>,
) -> Result<Outcome> {
    let total = plan.samples.end - plan.samples.start;
    let mut stats = RenderStats::default();
    let mut chunk = 1u32;
    let mut done = state.acc.sample_counts().0;
    let mut last_save = Instant::now();
    let mut checkpoints = 0;
    let mut passes = 0u32;
    while done < total && !plan.cancel.load(Ordering::Relaxed) {
        let n = chunk.min(total - done);
        // Pixels ahead of the others (an interrupted chunk) are caught up with first.
        let end = (done + n).max(state.acc.sample_counts().1);
        let bar = progress(end - done);
        let s = backend.render(plan.samples.start..plan.samples.start + end, &mut state.acc, plan.cancel, bar.as_ref())?;
        stats.add(&s, passes == 0);
        passes += end - done;
        done = state.acc.sample_counts().0;
        let per_pass = stats.time / passes.max(1);
        if let Some(limit) = plan.time_limit {
            if stats.time + per_pass > limit {
                break;
            }
        } else {
            let target = CHUNK_TIME.as_secs_f64() / per_pass.as_secs_f64().max(1e-6);
            chunk = (target as u32).clamp(1, 1024);
        }
        if let Some((path, interval)) = plan.checkpoint {
            if last_save.elapsed() >= interval && done < total {
                state.save(path)?;
                checkpoints += 1;
                last_save = Instant::now();
            }
        }
    }
    if let Some((path, _)) = plan.checkpoint {
        state.save(path)?;
        checkpoints += 1;
    }
    Ok(Outcome { stats, interrupted: plan.cancel.load(Ordering::Relaxed) && done < total, checkpoints })
}

#[cfg(test)]
mod tests {
    use super::*;
    use skyport::Rgb;

    #[test]
    fn states_round_trip_and_reject_garbage() {
        let identity = vec![("scene".to_string(), "a \"b\"\nc".to_string()), ("seed".to_string(), "7".to_string())];
        let mut state = State::new(identity.clone(), 5, 3, 2);
        state.acc.pixels[1].add(Rgb::new(0.5, 1e-9, 3.0));
        let back = State::from_bytes(&state.to_bytes()).unwrap();
        assert_eq!(back.first, 5);
        assert_eq!(back.acc.pixels, state.acc.pixels);
        assert!(back.check_identity(Path::new("s"), &identity).is_ok());
        let other = vec![("seed".to_string(), "8".to_string())];
        let err = back.check_identity(Path::new("s"), &other).unwrap_err().to_string();
        assert!(err.contains("seed was '7', now '8'"), "{err}");
        // A key the state lacks (an older skyport's) stands for the option not given.
        let newer = [identity.clone(), vec![("env".to_string(), "scene".to_string()), ("portals".to_string(), String::new())]].concat();
        assert!(back.check_identity(Path::new("s"), &newer).is_ok());
        let given = [identity.clone(), vec![("env".to_string(), "constant:1".to_string())]].concat();
        let err = back.check_identity(Path::new("s"), &given).unwrap_err().to_string();
        assert!(err.contains("env was '', now 'constant:1'"), "{err}");
        let bytes = state.to_bytes();
        assert!(is_state(&bytes));
        for bad in [&bytes[..bytes.len() - 1], b"skyport state 2\nfirst=x\nend\n", b"skyport state 1\nend\n", b"garbage"] {
            assert!(State::from_bytes(bad).is_err());
        }
    }
}
