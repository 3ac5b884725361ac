//! The optional parallel path: the per-edge work of sealing and verifying is
//! independent, so it can be split in contiguous chunks over scoped threads and
//! joined in edge order. Results are identical to the sequential path.

/// Below this many items a second thread costs more than it saves.
const MIN_PER_THREAD: usize = 4096;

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
    let threads = threads.min(items.len() / MIN_PER_THREAD).max(1);
    if threads == 1 {
        return items.iter().map(f).collect();
    }
    let chunk = items.len().div_ceil(threads);
    let f = &f;
    // A worker of a C call is inside its panic boundary too (its panic is
    // re-raised on the calling thread and reported there), so it stays silent.
    let quiet = crate::ffi::error::Boundary::active();
    std::thread::scope(|s| {
        let handles: Vec<_> = items
            .chunks(chunk)
            .map(|part| {
                s.spawn(move || {
                    let _inside = quiet.then(crate::ffi::error::Boundary::enter);
                    part.iter().map(f).collect::<Vec<R>>()
                })
            })
            .collect();
        let mut out = Vec::with_capacity(items.len());
        for h in handles {
            match h.join() {
                Ok(v) => out.extend(v),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
        out
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn same_as_sequential_in_order() {
        let items: Vec<u64> = (0..20_000).collect();
        let seq: Vec<u64> = items.iter().map(|x| x * x + 1).collect();
        for t in [1, 2, 3, 8] {
            assert_eq!(super::map(&items, t, |x| x * x + 1), seq);
        }
    }
}
