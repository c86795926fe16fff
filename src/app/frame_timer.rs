//! How long the UI thread works on a frame (the solver runs elsewhere): a running mean and the
//! worst frame of the last second, shown in the editor's top bar. With `QUADPLAN_FRAME_STATS`
//! set, the editor also prints one line per second to stderr (for measuring under Xvfb), with
//! the worst time of each part of the frame and the thread's CPU time (Linux), which tells
//! work from waiting for a core.

use std::time::{Duration, Instant};

/// Frame-work statistics over a sliding one-second window.
#[derive(Debug, Clone, Default)]
pub struct FrameTimer {
    window: Vec<(Instant, Duration)>,
    last_report: Option<Instant>,
    /// Worst time per part of the frame since the last report (ms).
    section_max: Vec<(&'static str, f64)>,
    /// Worst CPU time of a frame since the last report (ms), where the OS tells it.
    cpu_max_ms: f64,
    /// Worst time of a frame spent runnable but waiting for a core (ms).
    queued_max_ms: f64,
    cpu_at_start: Option<[u64; 2]>,
    mark: Option<Instant>,
}

/// CPU time of the calling thread and its time waiting for a core, in ns (Linux:
/// `/proc/thread-self/schedstat`).
fn thread_cpu_ns() -> Option<[u64; 2]> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let mut fields = text.split_whitespace().map(|f| f.parse::<u64>().ok());
    Some([fields.next()??, fields.next()??])
}

impl FrameTimer {
    /// Starts a frame whose parts are timed with [`FrameTimer::section`] (stats mode only).
    pub fn begin(&mut self, started: Instant) {
        self.mark = Some(started);
        self.cpu_at_start = thread_cpu_ns();
    }

    /// Ends the part of the frame called `name` (since the last mark).
    pub fn section(&mut self, name: &'static str) {
        let Some(mark) = self.mark else {
            return;
        };
        let now = Instant::now();
        let ms = now.duration_since(mark).as_secs_f64() * 1e3;
        self.mark = Some(now);
        match self.section_max.iter_mut().find(|(n, _)| *n == name) {
            Some((_, max)) => *max = max.max(ms),
            None => self.section_max.push((name, ms)),
        }
    }

    /// Adds a part measured elsewhere (e.g. inside the viewport), in ms.
    pub fn add_section(&mut self, name: &'static str, ms: f64) {
        if self.mark.is_none() {
            return;
        }
        match self.section_max.iter_mut().find(|(n, _)| *n == name) {
            Some((_, max)) => *max = max.max(ms),
            None => self.section_max.push((name, ms)),
        }
    }

    /// Records one frame's work.
    pub fn record(&mut self, started: Instant) {
        if let (Some(a), Some(b)) = (self.cpu_at_start.take(), thread_cpu_ns()) {
            self.cpu_max_ms = self.cpu_max_ms.max(b[0].saturating_sub(a[0]) as f64 * 1e-6);
            self.queued_max_ms = self
                .queued_max_ms
                .max(b[1].saturating_sub(a[1]) as f64 * 1e-6);
        }
        let now = Instant::now();
        self.window.push((now, now.duration_since(started)));
        self.window
            .retain(|(at, _)| now.duration_since(*at) <= Duration::from_secs(1));
    }

    /// Mean frame work over the window, in ms.
    pub fn mean_ms(&self) -> f64 {
        if self.window.is_empty() {
            return 0.0;
        }
        let total: Duration = self.window.iter().map(|(_, d)| *d).sum();
        total.as_secs_f64() * 1e3 / self.window.len() as f64
    }

    /// Worst frame work over the window, in ms.
    pub fn max_ms(&self) -> f64 {
        self.window
            .iter()
            .map(|(_, d)| d.as_secs_f64() * 1e3)
            .fold(0.0, f64::max)
    }

    /// Once a second: a line with the window's frame count, mean and worst (for logs).
    pub fn report(&mut self, note: &str) -> Option<String> {
        let now = Instant::now();
        let last = *self.last_report.get_or_insert(now);
        if now.duration_since(last) < Duration::from_secs(1) {
            return None;
        }
        self.last_report = Some(now);
        let sections = self
            .section_max
            .iter()
            .map(|(name, ms)| format!("{name} {ms:.2}"))
            .collect::<Vec<_>>()
            .join(", ");
        let line = format!(
            "frame work: {} frames, mean {:.2} ms, max {:.2} ms (max CPU {:.2} ms, max waiting \
             for a core {:.2} ms; max of parts: {sections}){note}",
            self.window.len(),
            self.mean_ms(),
            self.max_ms(),
            self.cpu_max_ms,
            self.queued_max_ms,
        );
        self.section_max.clear();
        self.cpu_max_ms = 0.0;
        self.queued_max_ms = 0.0;
        Some(line)
    }

    /// The overlay text.
    pub fn text(&self) -> String {
        format!(
            "UI frame work {:.1} ms (max {:.1} ms over 1 s)",
            self.mean_ms(),
            self.max_ms()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_max_of_recorded_frames() {
        let mut timer = FrameTimer::default();
        assert_eq!(timer.mean_ms(), 0.0);
        let started = Instant::now() - Duration::from_millis(3);
        timer.record(started);
        assert!(timer.max_ms() >= 3.0 && timer.mean_ms() >= 3.0);
        assert!(timer.text().contains("UI frame work"));
    }
}
