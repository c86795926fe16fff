//! How long the UI thread works on a frame (the solver runs elsewhere): a running mean and the
//! worst frame of the last second, shown in the editor's top bar. With `QUADPLAN_FRAME_STATS`
//! set, the editor also prints one line per second to stderr (for measuring under Xvfb).

use std::time::{Duration, Instant};

/// Frame-work statistics over a sliding one-second window.
#[derive(Debug, Clone, Default)]
pub struct FrameTimer {
    window: Vec<(Instant, Duration)>,
    last_report: Option<Instant>,
}

impl FrameTimer {
    /// Records one frame's work.
    pub fn record(&mut self, started: Instant) {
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
        Some(format!(
            "frame work: {} frames, mean {:.2} ms, max {:.2} ms{note}",
            self.window.len(),
            self.mean_ms(),
            self.max_ms()
        ))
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
