//! Progress reports and cancellation of long calls
//! ([`crate::seal_with_progress`], [`crate::verify_with_progress`]).
//!
//! A call is split into phases (topology, decomposition, the per-edge passes),
//! each covering a fixed share of the whole. The callback receives the fraction
//! done, in `[0, 1]`, never decreasing; it is called on the calling thread only
//! (worker threads of [`crate::Params::threads`] never call it), at most
//! [`MAX_REPORTS`] times per call: only when the fraction has crossed the next
//! whole percent, and once with exactly `1.0` when the work is complete.
//! Returning `false` cancels the call, which then returns
//! [`crate::Error::Cancelled`] and changes nothing (a seal leaves the mesh as
//! it was). The answer to the final `1.0` is ignored: the work is done.

use crate::error::{Error, Result};

/// Most calls of the callback in one library call (one per whole percent).
pub const MAX_REPORTS: u32 = 100;

/// The state of one call's progress: the callback, the current phase's share
/// of the whole, and the last percent reported.
pub(crate) struct Tracker<'a> {
    callback: Option<&'a mut dyn FnMut(f32) -> bool>,
    /// Start and end of the current phase, as fractions of the whole call.
    start: f32,
    end: f32,
    /// Highest percent reported so far (0: none yet).
    percent: u32,
    cancelled: bool,
    /// The share of the whole that phases are fractions of (a pass of a call
    /// that runs its phases more than once: see [`Tracker::window`]).
    lo: f32,
    hi: f32,
}

impl<'a> Tracker<'a> {
    /// A tracker that reports nothing and never cancels (the plain API).
    pub(crate) fn none() -> Tracker<'static> {
        Tracker {
            callback: None,
            start: 0.0,
            end: 1.0,
            percent: 0,
            cancelled: false,
            lo: 0.0,
            hi: 1.0,
        }
    }

    pub(crate) fn new(callback: &'a mut dyn FnMut(f32) -> bool) -> Tracker<'a> {
        Tracker {
            callback: Some(callback),
            ..Tracker::none()
        }
    }

    /// Whether anyone listens (callers skip bookkeeping otherwise).
    pub(crate) fn active(&self) -> bool {
        self.callback.is_some()
    }

    /// Phases from now on are fractions of `lo..hi` of the whole call (never
    /// below what was reported): a seal that seals a moved mesh again gives
    /// each pass its own share, so that the later passes report (and can be
    /// cancelled) too.
    pub(crate) fn window(&mut self, lo: f32, hi: f32) {
        self.lo = lo.max(self.start).min(1.0);
        self.hi = hi.clamp(self.lo, 1.0);
    }

    fn mapped(&self, x: f32) -> f32 {
        self.lo + (self.hi - self.lo) * x
    }

    /// Enter the phase from `start` to `end` of the current window (the
    /// whole call unless [`Tracker::window`] said otherwise); reports `start`.
    /// Err when the caller cancelled.
    pub(crate) fn phase(&mut self, start: f32, end: f32) -> Result<()> {
        let (start, end) = (self.mapped(start), self.mapped(end));
        self.start = start.max(self.start);
        self.end = end.max(self.start);
        self.at(0.0)
    }

    /// Report `within` (0..=1) of the current phase. Err when the caller
    /// cancelled, now or before.
    pub(crate) fn at(&mut self, within: f32) -> Result<()> {
        if self.cancelled {
            return Err(Error::Cancelled);
        }
        let Some(cb) = self.callback.as_mut() else {
            return Ok(());
        };
        let f = self.start + (self.end - self.start) * within.clamp(0.0, 1.0);
        // Whole percents only, 1..=99: the 100th call is `finish`.
        let p = ((f * 100.0) as u32).min(MAX_REPORTS - 1);
        if p <= self.percent {
            return Ok(());
        }
        self.percent = p;
        if !cb(p as f32 / 100.0) {
            self.cancelled = true;
            return Err(Error::Cancelled);
        }
        Ok(())
    }

    /// The work is done: report exactly 1.0 (its answer is ignored).
    pub(crate) fn finish(&mut self) {
        if let Some(cb) = self.callback.as_mut() {
            if !self.cancelled {
                self.percent = MAX_REPORTS;
                let _ = cb(1.0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_most_one_call_per_percent_non_decreasing_ending_at_one() {
        let mut seen = Vec::new();
        let mut cb = |f: f32| {
            seen.push(f);
            true
        };
        let mut t = Tracker::new(&mut cb);
        for (a, b) in [(0.0, 0.3), (0.3, 0.31), (0.2, 0.9), (0.9, 1.0)] {
            t.phase(a, b).unwrap();
            for i in 0..=1000 {
                t.at(i as f32 / 1000.0).unwrap();
            }
        }
        t.finish();
        assert!(seen.len() <= MAX_REPORTS as usize, "{} calls", seen.len());
        assert!(seen.windows(2).all(|w| w[0] < w[1]), "{seen:?}");
        assert_eq!(*seen.last().unwrap(), 1.0);
        assert!(seen.len() >= 90, "{} calls", seen.len());
    }

    #[test]
    fn windows_map_phases_onto_their_share_and_keep_reporting() {
        let mut seen = Vec::new();
        let mut cb = |f: f32| {
            seen.push(f);
            true
        };
        let mut t = Tracker::new(&mut cb);
        for (lo, hi) in [(0.0, 0.5), (0.5, 0.75), (0.75, 1.0)] {
            t.window(lo, hi);
            for (a, b) in [(0.0, 0.2), (0.2, 1.0)] {
                t.phase(a, b).unwrap();
                for i in 0..=100 {
                    t.at(i as f32 / 100.0).unwrap();
                }
            }
        }
        t.finish();
        // Each window reports about its share of the percents.
        let within = |lo: f32, hi: f32| seen.iter().filter(|&&f| f > lo && f <= hi).count();
        assert!(
            within(0.0, 0.5) >= 45 && within(0.5, 0.75) >= 20 && within(0.75, 1.0) >= 20,
            "{seen:?}"
        );
        assert!(seen.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn a_false_answer_cancels_and_stays_cancelled() {
        let mut n = 0;
        let mut cb = |f: f32| {
            n += 1;
            f < 0.5
        };
        let mut t = Tracker::new(&mut cb);
        t.phase(0.0, 1.0).unwrap();
        let mut stopped = None;
        for i in 0..=100 {
            if t.at(i as f32 / 100.0).is_err() {
                stopped = Some(i);
                break;
            }
        }
        assert_eq!(stopped, Some(50));
        assert_eq!(t.at(0.0), Err(Error::Cancelled));
        assert_eq!(t.phase(0.6, 0.7), Err(Error::Cancelled));
        t.finish();
        assert_eq!(n, 50, "no call after the cancelling one");
    }
}
