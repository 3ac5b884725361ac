//! The progress bar of `seal` and `verify` on stderr: drawn only when stderr is
//! a terminal and the work has taken more than [`DELAY`] (short calls and
//! redirected output stay silent), erased when the work ends.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// Work shorter than this shows no bar.
pub const DELAY: Duration = Duration::from_millis(500);

const WIDTH: usize = 30;

pub struct Bar<W: Write> {
    label: &'static str,
    out: Option<W>,
    start: Instant,
    shown: bool,
}

impl Bar<std::io::Stderr> {
    /// A bar on stderr, or none when stderr is not a terminal.
    pub fn stderr(label: &'static str) -> Self {
        let err = std::io::stderr();
        let on = err.is_terminal();
        Bar::new(label, on.then_some(err))
    }
}

impl<W: Write> Bar<W> {
    /// A bar writing to `out` (None: draw nothing).
    pub fn new(label: &'static str, out: Option<W>) -> Self {
        Bar {
            label,
            out,
            start: Instant::now(),
            shown: false,
        }
    }

    /// The library's progress callback: draws `fraction` once the work has
    /// lasted [`DELAY`]; never cancels.
    pub fn update(&mut self, fraction: f32) -> bool {
        let elapsed = self.start.elapsed();
        self.draw(fraction, elapsed);
        true
    }

    /// Draw `fraction` as if `elapsed` had passed (the clock is a parameter
    /// so that tests can drive it).
    pub fn draw(&mut self, fraction: f32, elapsed: Duration) {
        let Some(out) = self.out.as_mut() else {
            return;
        };
        if fraction >= 1.0 {
            if self.shown {
                // Erase the bar: what follows is the command's own output.
                let _ = write!(out, "\r\x1b[2K");
                let _ = out.flush();
                self.shown = false;
            }
            return;
        }
        if elapsed < DELAY {
            return;
        }
        let filled = ((fraction.clamp(0.0, 1.0) * WIDTH as f32) as usize).min(WIDTH);
        let _ = write!(
            out,
            "\r{} [{}{}] {:3.0}%",
            self.label,
            "#".repeat(filled),
            " ".repeat(WIDTH - filled),
            fraction * 100.0
        );
        let _ = out.flush();
        self.shown = true;
    }

    /// The work stopped (done or failed): erase a bar still on screen.
    pub fn finish(&mut self) {
        self.draw(1.0, self.start.elapsed());
    }

    /// What was written (tests).
    pub fn into_inner(mut self) -> Option<W> {
        self.shown = false;
        self.out.take()
    }
}

impl<W: Write> Drop for Bar<W> {
    fn drop(&mut self) {
        if self.shown {
            if let Some(out) = self.out.as_mut() {
                let _ = write!(out, "\r\x1b[2K");
                let _ = out.flush();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(bar: Bar<Vec<u8>>) -> String {
        String::from_utf8(bar.into_inner().unwrap()).unwrap()
    }

    #[test]
    fn silent_before_the_delay_and_when_not_a_terminal() {
        let mut bar = Bar::new("sealing", Some(Vec::new()));
        bar.draw(0.3, Duration::from_millis(100));
        bar.draw(1.0, Duration::from_millis(200));
        assert_eq!(text(bar), "");
        let mut none: Bar<Vec<u8>> = Bar::new("sealing", None);
        none.draw(0.5, Duration::from_secs(5));
        assert!(none.into_inner().is_none());
    }

    #[test]
    fn drawn_after_the_delay_and_erased_at_the_end() {
        let mut bar = Bar::new("verifying", Some(Vec::new()));
        bar.draw(0.1, Duration::from_millis(100));
        bar.draw(0.5, Duration::from_millis(700));
        bar.draw(1.0, Duration::from_millis(900));
        let t = text(bar);
        assert!(t.starts_with("\rverifying [###############"), "{t:?}");
        assert!(t.contains(" 50%"), "{t:?}");
        assert!(!t.contains(" 10%"), "{t:?}");
        assert!(t.ends_with("\r\x1b[2K"), "{t:?}");
    }
}
