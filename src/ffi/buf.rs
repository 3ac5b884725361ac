//! Checked views of caller buffers.

use crate::error::{Error, Result};

/// Elements of `count` items of `per` values each, rejecting overflow of the
/// element count or of the byte size (`isize::MAX`).
pub(crate) fn elements<T>(count: usize, per: usize, what: &str) -> Result<usize> {
    count
        .checked_mul(per)
        .filter(|n| {
            n.checked_mul(std::mem::size_of::<T>())
                .is_some_and(|b| b <= isize::MAX as usize)
        })
        .ok_or_else(|| Error::TooLarge(format!("{count} {what} overflow the address space")))
}

fn aligned<T>(p: *const T, what: &'static str) -> Result<()> {
    if p.is_null() {
        return Err(Error::NullPointer(what));
    }
    if (p as usize) % std::mem::align_of::<T>() != 0 {
        return Err(Error::InvalidArgument(format!(
            "{what} is not aligned for its element type"
        )));
    }
    Ok(())
}

/// A caller input buffer of `len` elements (`len` already overflow-checked).
///
/// # Safety
/// `p` must point to `len` readable, initialised elements.
pub(crate) unsafe fn input<'a, T>(p: *const T, len: usize, what: &'static str) -> Result<&'a [T]> {
    aligned(p, what)?;
    Ok(std::slice::from_raw_parts(p, len))
}

/// A caller output buffer of capacity `cap` that must hold `needed` elements.
///
/// # Safety
/// `p` must point to `cap` writable elements.
pub(crate) unsafe fn output<'a, T>(
    p: *mut T,
    cap: usize,
    needed: usize,
    what: &'static str,
) -> Result<&'a mut [T]> {
    aligned(p, what)?;
    if cap < needed {
        return Err(Error::BufferTooSmall { needed, given: cap });
    }
    Ok(std::slice::from_raw_parts_mut(p, needed))
}

/// Write `values` (exactly `needed` of them) into a checked caller buffer.
///
/// # Safety
/// As [`output`].
pub(crate) unsafe fn copy_out<T>(
    p: *mut T,
    cap: usize,
    needed: usize,
    what: &'static str,
    values: impl IntoIterator<Item = T>,
) -> Result<()> {
    let dst = output(p, cap, needed, what)?;
    for (d, v) in dst.iter_mut().zip(values) {
        *d = v;
    }
    Ok(())
}

/// Check an out-pointer before doing any work.
pub(crate) fn out_ptr<T>(p: *mut T, what: &'static str) -> Result<()> {
    aligned(p, what)
}
