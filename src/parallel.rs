//! The optional parallel path: the per-edge work of sealing and verifying is
//! independent, so it is split in contiguous blocks, computed on scoped threads
//! (the calling thread takes blocks too) and joined in block order. Results are
//! identical to the sequential path whatever the thread count.

use crate::error::Result;
use crate::progress::Tracker;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Below this many items a second thread costs more than it saves.
const MIN_PER_THREAD: usize = 4096;

/// Blocks per pass: the granularity of progress reports, cancellation and load
/// balancing (blocks are claimed one at a time, so an uneven block does not
/// leave a thread idle for long).
const BLOCKS: usize = 64;

/// Threads to use for `requested` (0 = all available cores).
pub(crate) fn thread_count(requested: u32) -> usize {
    match requested {
        0 => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        n => n as usize,
    }
}

/// `items.iter().map(f).collect()`, on up to `threads` threads.
pub(crate) fn map<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    match map_tracked(items, threads, f, &mut Tracker::none()) {
        Ok(v) => v,
        Err(_) => unreachable!("an untracked map is never cancelled"),
    }
}

/// [`map`], reporting the share of blocks done to `tracker` (as the fraction
/// of its current phase) from the calling thread after each block the calling
/// thread finishes; a cancellation stops every thread at its next block and
/// returns the error.
pub(crate) fn map_tracked<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> R + Sync,
    tracker: &mut Tracker,
) -> Result<Vec<R>> {
    let n = items.len();
    let threads = threads.min(n / MIN_PER_THREAD).max(1);
    if threads == 1 && !tracker.active() {
        return Ok(items.iter().map(f).collect());
    }
    let size = n.div_ceil(BLOCKS).max(1);
    let parts = blocks(n.div_ceil(size), threads, tracker, |b| {
        items[b * size..((b + 1) * size).min(n)]
            .iter()
            .map(&f)
            .collect::<Vec<R>>()
    })?;
    let mut out = Vec::with_capacity(n);
    for v in parts {
        out.extend(v);
    }
    Ok(out)
}

/// `f` of contiguous ranges that cover `0..n` in order (one range when one
/// thread is used), on up to `threads` threads: for passes that build their
/// own output per range (then joined in range order by the caller).
pub(crate) fn map_ranges<R: Send>(
    n: usize,
    threads: usize,
    f: impl Fn(std::ops::Range<usize>) -> R + Sync,
) -> Vec<R> {
    let threads = threads.min(n / MIN_PER_THREAD).max(1);
    if threads == 1 {
        return vec![f(0..n)];
    }
    let size = n.div_ceil(BLOCKS).max(1);
    let out = blocks(n.div_ceil(size), threads, &mut Tracker::none(), |b| {
        f(b * size..((b + 1) * size).min(n))
    });
    match out {
        Ok(v) => v,
        Err(_) => unreachable!("an untracked pass is never cancelled"),
    }
}

/// `f(acc, range)` over contiguous ranges that cover `0..n` in order, with
/// progress and cancellation as in [`map_tracked`]: on one thread a single
/// accumulator takes every range in turn (one result, nothing to join); on
/// several, each block gets its own `init()` and the accumulators come back in
/// block order (the caller joins them). `init(m)`: an accumulator for `m`
/// items in all.
pub(crate) fn fold_ranges_tracked<A: Send>(
    n: usize,
    threads: usize,
    tracker: &mut Tracker,
    init: impl Fn(usize) -> A + Sync,
    f: impl Fn(&mut A, std::ops::Range<usize>) + Sync,
) -> Result<Vec<A>> {
    let threads = threads.min(n / MIN_PER_THREAD).max(1);
    let size = n.div_ceil(BLOCKS).max(1);
    let count = n.div_ceil(size);
    if threads == 1 {
        let mut acc = init(n);
        if !tracker.active() {
            f(&mut acc, 0..n);
            return Ok(vec![acc]);
        }
        for b in 0..count {
            f(&mut acc, b * size..((b + 1) * size).min(n));
            tracker.at((b + 1) as f32 / count as f32)?;
        }
        return Ok(vec![acc]);
    }
    blocks(count, threads, tracker, |b| {
        let r = b * size..((b + 1) * size).min(n);
        let mut acc = init(r.len());
        f(&mut acc, r);
        acc
    })
}

/// `f(i)` for i in `0..parts`, in order, one part per thread (the calling
/// thread included): for passes that each stream the whole input and keep
/// their own share of it, so the part count is the thread count.
pub(crate) fn each<R: Send>(parts: usize, f: impl Fn(usize) -> R + Sync) -> Vec<R> {
    match blocks(parts, parts, &mut Tracker::none(), f) {
        Ok(v) => v,
        Err(_) => unreachable!("an untracked pass is never cancelled"),
    }
}

/// `block(b)` for b in `0..count`, in order, on `threads` threads (the calling
/// thread included) claiming blocks one at a time; progress as in [`map_tracked`].
fn blocks<R: Send>(
    count: usize,
    threads: usize,
    tracker: &mut Tracker,
    block: impl Fn(usize) -> R + Sync,
) -> Result<Vec<R>> {
    if threads <= 1 {
        let mut out = Vec::with_capacity(count);
        for b in 0..count {
            out.push(block(b));
            tracker.at((b + 1) as f32 / count as f32)?;
        }
        return Ok(out);
    }
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    // Claim blocks until none is left (or the call was cancelled); each block's
    // result with its index.
    let work = |on_block: &mut dyn FnMut() -> bool| {
        let mut mine: Vec<(usize, R)> = Vec::new();
        while !stop.load(Ordering::Relaxed) {
            let b = next.fetch_add(1, Ordering::Relaxed);
            if b >= count {
                break;
            }
            mine.push((b, block(b)));
            done.fetch_add(1, Ordering::Relaxed);
            if !on_block() {
                stop.store(true, Ordering::Relaxed);
            }
        }
        mine
    };
    // A worker of a C call is inside its panic boundary too (its panic is
    // re-raised on the calling thread and reported there), so it stays silent.
    let quiet = crate::ffi::error::Boundary::active();
    let mut cancelled = Ok(());
    let parts: Vec<Vec<(usize, R)>> = std::thread::scope(|s| {
        let work = &work;
        let handles: Vec<_> = (1..threads)
            .map(|_| {
                s.spawn(move || {
                    let _inside = quiet.then(crate::ffi::error::Boundary::enter);
                    work(&mut || true)
                })
            })
            .collect();
        let mut report = || {
            let r = tracker.at(done.load(Ordering::Relaxed) as f32 / count as f32);
            let go = r.is_ok();
            if cancelled.is_ok() {
                cancelled = r;
            }
            go
        };
        let mut all = vec![work(&mut report)];
        for h in handles {
            match h.join() {
                Ok(v) => all.push(v),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
        all
    });
    cancelled?;
    let mut slots: Vec<Option<R>> = (0..count).map(|_| None).collect();
    for (b, v) in parts.into_iter().flatten() {
        slots[b] = Some(v);
    }
    tracker.at(1.0)?;
    Ok(slots
        .into_iter()
        .map(|v| v.expect("every block was computed"))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;

    #[test]
    fn same_as_sequential_in_order() {
        let items: Vec<u64> = (0..20_000).collect();
        let seq: Vec<u64> = items.iter().map(|x| x * x + 1).collect();
        for t in [1, 2, 3, 8] {
            assert_eq!(super::map(&items, t, |x| x * x + 1), seq);
            let mut calls = Vec::new();
            let mut cb = |f: f32| {
                calls.push(f);
                true
            };
            let mut tracker = Tracker::new(&mut cb);
            tracker.phase(0.0, 1.0).unwrap();
            let got = map_tracked(&items, t, |x| x * x + 1, &mut tracker).unwrap();
            assert_eq!(got, seq, "{t} threads");
            assert!(calls.windows(2).all(|w| w[0] <= w[1]));
            assert!(calls.len() <= 100);
        }
    }

    #[test]
    fn ranges_cover_in_order() {
        for (n, t) in [(0, 2), (10, 4), (20_000, 1), (20_000, 2), (50_001, 4)] {
            let r = map_ranges(n, t, |r| r);
            assert_eq!(r.first().map(|r| r.start), Some(0));
            assert_eq!(r.last().map(|r| r.end), Some(n));
            assert!(r.windows(2).all(|w| w[0].end == w[1].start));
            assert_eq!(r.len() > 1, t > 1 && n >= 2 * MIN_PER_THREAD);
        }
    }

    #[test]
    fn cancelled_on_every_thread_count() {
        let items: Vec<u64> = (0..50_000).collect();
        for t in [1, 2, 4] {
            let computed = AtomicUsize::new(0);
            let mut cb = |f: f32| f < 0.2;
            let mut tracker = Tracker::new(&mut cb);
            tracker.phase(0.0, 1.0).unwrap();
            let r = map_tracked(
                &items,
                t,
                |x| {
                    computed.fetch_add(1, Ordering::Relaxed);
                    *x
                },
                &mut tracker,
            );
            assert_eq!(r, Err(Error::Cancelled), "{t} threads");
            if t == 1 {
                // Stopped at the report that crossed 20%, before the next block.
                let n = computed.load(Ordering::Relaxed);
                assert!(n >= items.len() / 5 && n < items.len() / 4, "{n}");
            }
        }
    }
}
