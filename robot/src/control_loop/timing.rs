//! Deadline monitoring: per-sample work time against its deadline, with statistics.

use std::time::Duration;

/// Per-sample timing statistics. Samples go into a buffer reserved at start-up, so
/// recording never allocates until `capacity` samples (it then keeps min/max/count
/// exact and stops storing values for the percentiles).
#[derive(Debug, Clone)]
pub struct TimingStats {
    work_s: Vec<f64>,
    count: u64,
    misses: u64,
    consecutive_misses: u32,
    min_s: f64,
    max_s: f64,
    overruns: u64,
}

/// Summary of the per-sample work times, s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TimingSummary {
    /// Samples measured.
    pub samples: u64,
    /// Shortest.
    pub min_s: f64,
    /// Median.
    pub median_s: f64,
    /// 99th percentile.
    pub p99_s: f64,
    /// Longest.
    pub max_s: f64,
    /// Samples whose work overran the deadline.
    pub misses: u64,
    /// Periods that started late because the previous one overran the whole period.
    pub late_starts: u64,
}

impl TimingStats {
    /// Room for `capacity` samples.
    pub fn with_capacity(capacity: usize) -> Self {
        TimingStats {
            work_s: Vec::with_capacity(capacity),
            count: 0,
            misses: 0,
            consecutive_misses: 0,
            min_s: f64::INFINITY,
            max_s: 0.0,
            overruns: 0,
        }
    }

    /// Records one sample's work time; returns whether it met `deadline`.
    pub fn record(&mut self, work: Duration, deadline: Duration) -> bool {
        let s = work.as_secs_f64();
        if self.work_s.len() < self.work_s.capacity() {
            self.work_s.push(s);
        }
        self.count += 1;
        self.min_s = self.min_s.min(s);
        self.max_s = self.max_s.max(s);
        let met = work <= deadline;
        if met {
            self.consecutive_misses = 0;
        } else {
            self.misses += 1;
            self.consecutive_misses = self.consecutive_misses.saturating_add(1);
        }
        met
    }

    /// A period that began late (the previous one ran past its end).
    pub fn late_start(&mut self) {
        self.overruns += 1;
    }

    /// Missed deadlines in a row so far.
    pub fn consecutive_misses(&self) -> u32 {
        self.consecutive_misses
    }

    /// Min / median / p99 / max (sorts a copy: call at the end, not per sample).
    pub fn summary(&self) -> TimingSummary {
        if self.count == 0 {
            return TimingSummary::default();
        }
        let mut v = self.work_s.clone();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| v.get(((v.len().saturating_sub(1)) as f64 * p).round() as usize).copied().unwrap_or(0.0);
        TimingSummary {
            samples: self.count,
            min_s: self.min_s,
            median_s: q(0.5),
            p99_s: q(0.99),
            max_s: self.max_s,
            misses: self.misses,
            late_starts: self.overruns,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_and_misses() {
        let mut t = TimingStats::with_capacity(100);
        let d = Duration::from_millis(10);
        for ms in 1..=100u64 {
            t.record(Duration::from_millis(ms), d);
        }
        let s = t.summary();
        assert_eq!(s.samples, 100);
        assert_eq!(s.misses, 90);
        assert!((s.min_s - 0.001).abs() < 1e-12 && (s.max_s - 0.1).abs() < 1e-12);
        assert!((s.median_s - 0.051).abs() < 1e-9 || (s.median_s - 0.050).abs() < 1e-9);
        assert!((s.p99_s - 0.099).abs() < 1e-9 || (s.p99_s - 0.1).abs() < 1e-9);
        assert_eq!(t.consecutive_misses(), 90);
        assert!(t.record(Duration::from_millis(1), d));
        assert_eq!(t.consecutive_misses(), 0);
    }
}
