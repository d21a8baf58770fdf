//! Progress of a batch command: the trial bar on a terminal, and the simulated control cycles,
//! so that a long trial shows that it runs before it ends (on a terminal in the bar's message;
//! elsewhere as a line on stderr every `SPH_SWARM_PROGRESS_SECS` seconds, default 30; a
//! fraction such as 0.2 is allowed).

use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Cycles between two updates of the bar's message: formatting it every cycle would cost more
/// than the cycle of a small swarm.
const MESSAGE_EVERY: u64 = 500;

/// The progress of one batch: finished trials and simulated cycles.
pub struct BatchProgress {
    bar: ProgressBar,
    what: String,
    total: usize,
    terminal: bool,
    start: Instant,
    /// Milliseconds between two lines when stderr is not a terminal.
    line_every_ms: u64,
    cycles: AtomicU64,
    trials: AtomicU64,
    /// Elapsed milliseconds at the last line printed.
    last_line: AtomicU64,
}

impl BatchProgress {
    /// A progress display for `total` trials of the command `what`.
    pub fn new(total: usize, what: &str) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let target = if terminal { ProgressDrawTarget::stderr() } else { ProgressDrawTarget::hidden() };
        let bar = ProgressBar::with_draw_target(Some(total as u64), target);
        if let Ok(style) =
            ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} trials, {elapsed} elapsed, ETA {eta}")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(what.to_owned());
        // A long trial advances the bar only when it ends: tick so the elapsed time shows.
        bar.enable_steady_tick(std::time::Duration::from_secs(1));
        // A value that is not a positive number of seconds keeps the default.
        let line_every_ms = std::env::var("SPH_SWARM_PROGRESS_SECS")
            .ok()
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|s| s.is_finite() && *s >= 0.001)
            .map_or(30_000, |s| (s * 1000.0).round() as u64);
        BatchProgress {
            bar,
            what: what.to_owned(),
            total,
            terminal,
            start: Instant::now(),
            line_every_ms,
            cycles: AtomicU64::new(0),
            trials: AtomicU64::new(0),
            last_line: AtomicU64::new(0),
        }
    }

    /// One trial finished.
    pub fn trial(&self) {
        self.trials.fetch_add(1, Ordering::Relaxed);
        self.bar.inc(1);
    }

    /// One control cycle of some trial was simulated.
    pub fn cycle(&self) {
        let c = self.cycles.fetch_add(1, Ordering::Relaxed) + 1;
        if !c.is_multiple_of(MESSAGE_EVERY) {
            return;
        }
        if self.terminal {
            self.bar.set_message(format!("{} ({c} cycles)", self.what));
            return;
        }
        let ms = self.start.elapsed().as_millis() as u64;
        let last = self.last_line.load(Ordering::Relaxed);
        if ms >= last + self.line_every_ms
            && self.last_line.compare_exchange(last, ms, Ordering::Relaxed, Ordering::Relaxed).is_ok()
        {
            let secs = ms / 1000;
            eprintln!(
                "{}: {} of {} trials done, {c} control cycles simulated, {secs} s elapsed",
                self.what,
                self.trials.load(Ordering::Relaxed),
                self.total
            );
        }
    }

    /// Clear the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
