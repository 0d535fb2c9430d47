//! The progress bars: [`BarProgress`] over the samples of one render (`render`, `demo`), and
//! [`RunsBar`], one bar over a sequence of renders (a bench's runs, a reference's passes):
//! which run, and an ETA over all that is left.
//!
//! Runs are given as work up front: a number of pixel samples, or a time budget. The ETA of
//! sample runs comes from the sample rate measured so far (over all finished and running
//! sample runs), that of time runs from their budgets.

use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{HumanDuration, ProgressBar, ProgressStyle};
use skyport::render::Progress;

/// The work of one run.
#[derive(Clone, Copy, Debug)]
pub enum Work {
    /// This many pixel samples (pixels x samples per pixel).
    Samples(u64),
    /// Whole passes for this long.
    Time(Duration),
}

/// Positions of the bar: it shows the fraction of estimated total time elapsed.
const BAR_STEPS: u64 = 1000;

/// A progress bar over a list of runs; [`Progress`] for the renders inside them.
pub struct RunsBar {
    bar: Option<ProgressBar>,
    state: Mutex<State>,
}

struct State {
    runs: Vec<(String, Work)>,
    current: usize,
    run_start: Instant,
    /// Fraction of the current run done, from its rows.
    run_fraction: f64,
    /// Samples of finished sample runs, and the seconds they took.
    samples_done: u64,
    sample_seconds: f64,
    start: Instant,
}

impl RunsBar {
    /// A bar over `runs` (label, work); hidden when `quiet` (or when stderr is no terminal).
    pub fn new(quiet: bool, runs: Vec<(String, Work)>) -> Self {
        let bar = (!quiet).then(|| {
            let b = ProgressBar::new(BAR_STEPS);
            b.set_style(ProgressStyle::with_template("{bar:30} {elapsed_precise} {msg}").unwrap_or_else(|_| ProgressStyle::default_bar()));
            b.enable_steady_tick(Duration::from_millis(250));
            b
        });
        let now = Instant::now();
        let state = State { runs, current: 0, run_start: now, run_fraction: 0.0, samples_done: 0, sample_seconds: 0.0, start: now };
        Self { bar, state: Mutex::new(state) }
    }

    /// Starts run `k` (0-based).
    pub fn start(&self, k: usize) {
        if let Ok(mut s) = self.state.lock() {
            s.current = k;
            s.run_start = Instant::now();
            s.run_fraction = 0.0;
            self.draw(&s);
        }
    }

    /// Ends the current run.
    pub fn end(&self) {
        if let Ok(mut s) = self.state.lock() {
            if let Some(&(_, Work::Samples(n))) = s.runs.get(s.current) {
                s.samples_done += n;
                s.sample_seconds += s.run_start.elapsed().as_secs_f64();
            }
            s.current += 1;
            s.run_start = Instant::now();
            s.run_fraction = 0.0;
        }
    }

    /// Prints a line above the bar (or to stderr when there is no bar).
    pub fn println(&self, line: &str) {
        match &self.bar {
            Some(b) if !b.is_hidden() => b.println(line),
            _ => eprintln!("{line}"),
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }

    fn draw(&self, s: &State) {
        let Some(bar) = &self.bar else { return };
        let Some((label, _)) = s.runs.get(s.current) else { return };
        let msg = format!("run {}/{}: {label}", s.current + 1, s.runs.len());
        match s.eta() {
            Some(eta) => {
                let elapsed = s.start.elapsed().as_secs_f64();
                let total = elapsed + eta.as_secs_f64();
                bar.set_position(((elapsed / total.max(1e-9)) * BAR_STEPS as f64) as u64);
                bar.set_message(format!("{msg}, ETA {}", HumanDuration(eta)));
            }
            None => bar.set_message(format!("{msg}, ETA after the first run")),
        }
    }
}

impl State {
    /// Seconds left: the rest of the current run and all later runs.
    fn eta(&self) -> Option<Duration> {
        let running = self.run_start.elapsed().as_secs_f64();
        let mut samples = self.samples_done as f64;
        let mut seconds = self.sample_seconds;
        if let Some((_, Work::Samples(n))) = self.runs.get(self.current) {
            samples += *n as f64 * self.run_fraction;
            seconds += running;
        }
        let rate = (samples > 0.0 && seconds > 0.0).then(|| samples / seconds);
        let mut left = 0.0;
        for (k, (_, work)) in self.runs.iter().enumerate().skip(self.current) {
            let fraction_left = if k == self.current { 1.0 - self.run_fraction } else { 1.0 };
            left += match work {
                Work::Samples(n) => *n as f64 * fraction_left / rate?,
                Work::Time(d) if k == self.current => (d.as_secs_f64() - running).max(0.0),
                Work::Time(d) => d.as_secs_f64(),
            };
        }
        Some(Duration::from_secs_f64(left))
    }
}

impl Progress for RunsBar {
    fn rows_done(&self, done: u64, total: u64, _rays: u64) {
        if self.bar.is_none() {
            return;
        }
        if let Ok(mut s) = self.state.lock() {
            if let Some((_, Work::Samples(_))) = s.runs.get(s.current) {
                s.run_fraction = done as f64 / total.max(1) as f64;
            }
            self.draw(&s);
        }
    }
}

/// indicatif progress in samples (updated per finished row), with the ray throughput so far.
pub struct BarProgress {
    bar: Option<ProgressBar>,
    start: Instant,
    samples_per_row: u64,
}

impl BarProgress {
    /// A bar of `samples_per_row` samples per finished row; hidden when `quiet`.
    pub fn new(quiet: bool, samples_per_row: u64) -> Self {
        let bar = (!quiet).then(|| {
            let b = ProgressBar::new(0);
            b.set_style(
                ProgressStyle::with_template("{bar:40} {percent:>3}% {human_pos}/{human_len} samples, ETA {eta} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b.enable_steady_tick(Duration::from_millis(250));
            b
        });
        Self { bar, start: Instant::now(), samples_per_row }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl Progress for BarProgress {
    fn rows_done(&self, done: u64, total: u64, rays: u64) {
        if let Some(b) = &self.bar {
            b.set_length(total * self.samples_per_row);
            b.set_position(done * self.samples_per_row);
            let secs = self.start.elapsed().as_secs_f64().max(1e-6);
            b.set_message(format!("{:.2} Mrays/s", rays as f64 / secs / 1e6));
        }
    }
}
