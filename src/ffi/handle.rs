//! Type-tagged opaque handles.
//!
//! Every handle is a `Box` whose address is recorded, with its type's magic
//! number, in a process-wide registry of live handles. A pointer is only
//! dereferenced after the registry confirms it is a live handle of the expected
//! type, so a wrong-type, foreign or already freed pointer is reported as
//! `MESHSEAL_E_INVALID_HANDLE` without undefined behaviour. The magic number is
//! also stored in the struct and checked again (defence in depth).
//!
//! Limits: an address freed and then reused by a new handle of the same type is
//! live again (a stale pointer then refers to the new handle); and freeing a
//! handle while another thread is using it is a caller error.

use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::sync::{Mutex, MutexGuard};

/// A handle type: its magic number and its name in error messages.
pub(crate) trait Handle: Sized {
    const MAGIC: u64;
    const WHAT: &'static str;
    fn tag(&self) -> u64;
    fn clear_tag(&mut self);
}

/// Implements [`Handle`] for a struct with a `tag: u64` field.
macro_rules! handle {
    ($ty:ty, $magic:expr, $what:expr) => {
        impl $crate::ffi::handle::Handle for $ty {
            const MAGIC: u64 = $magic;
            const WHAT: &'static str = $what;
            fn tag(&self) -> u64 {
                self.tag
            }
            fn clear_tag(&mut self) {
                // SAFETY: `self.tag` is a valid, aligned, exclusive place.
                unsafe { std::ptr::write_volatile(&mut self.tag, 0) };
            }
        }
    };
}
pub(crate) use handle;

/// Live handle address -> magic. A B-tree rather than a hash map: its nodes are
/// referenced by their start, so leak checkers see them as reachable.
fn registry() -> MutexGuard<'static, BTreeMap<usize, u64>> {
    static LIVE: Mutex<BTreeMap<usize, u64>> = Mutex::new(BTreeMap::new());
    LIVE.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Box `h`, register it and return the raw pointer handed to C.
pub(crate) fn into_raw<H: Handle>(h: H) -> *mut H {
    let p = Box::into_raw(Box::new(h));
    registry().insert(p as usize, H::MAGIC);
    p
}

fn check<H: Handle>(p: *const H) -> Result<()> {
    if p.is_null() {
        return Err(Error::NullPointer(H::WHAT));
    }
    if registry().get(&(p as usize)) != Some(&H::MAGIC) {
        return Err(Error::InvalidHandle(H::WHAT));
    }
    // SAFETY: the registry says `p` is a live `H` created by `into_raw`.
    if unsafe { (*p).tag() } != H::MAGIC {
        return Err(Error::InvalidHandle(H::WHAT));
    }
    Ok(())
}

/// Shared access to a live handle.
///
/// # Safety
/// The handle must not be freed, or mutated by another thread, while the
/// reference lives (the documented threading contract of the C API).
pub(crate) unsafe fn get<'a, H: Handle>(p: *const H) -> Result<&'a H> {
    check(p)?;
    Ok(&*p)
}

/// Exclusive access to a live handle.
///
/// # Safety
/// As [`get`], and no other reference to the handle may exist meanwhile.
pub(crate) unsafe fn get_mut<'a, H: Handle>(p: *mut H) -> Result<&'a mut H> {
    check(p)?;
    Ok(&mut *p)
}

/// Unregister and drop a handle. NULL is a no-op.
///
/// # Safety
/// No other thread may be using the handle.
pub(crate) unsafe fn free<H: Handle>(p: *mut H) -> Result<()> {
    if p.is_null() {
        return Ok(());
    }
    let removed = {
        let mut live = registry();
        if live.get(&(p as usize)) == Some(&H::MAGIC) {
            live.remove(&(p as usize));
            true
        } else {
            false
        }
    };
    if !removed {
        return Err(Error::InvalidHandle(H::WHAT));
    }
    // SAFETY: `p` came from `Box::into_raw` in `into_raw` and was just
    // unregistered, so this is the only owner.
    let mut b = Box::from_raw(p);
    b.clear_tag();
    drop(b);
    Ok(())
}

/// Number of live handles of every type (for leak checks in tests).
pub(crate) fn live_count() -> usize {
    registry().len()
}
