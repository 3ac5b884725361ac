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

/// A caller output buffer of capacity `cap` that must hold `needed` elements:
/// the one convention of every copy-out function.
///
/// * `needed_out`, when not NULL, receives `needed` first, whatever happens next;
/// * `p` may be NULL only when `cap` is 0, and (NULL, 0) is a size query;
/// * `cap < needed` is `BufferTooSmall` and nothing is written;
/// * when `needed` is 0 nothing is written and `p` is not looked at (an empty
///   `std::vector`'s NULL `data()` is fine).
///
/// # Safety
/// `p` must point to `cap` writable elements; `needed_out` to a writable `usize`.
pub(crate) unsafe fn output<'a, T>(
    p: *mut T,
    cap: usize,
    needed: usize,
    needed_out: *mut usize,
    what: &'static str,
) -> Result<&'a mut [T]> {
    if !needed_out.is_null() {
        out_ptr(needed_out, "needed")?;
        needed_out.write(needed);
    }
    if p.is_null() && cap > 0 {
        return Err(Error::NullPointer(what));
    }
    if cap < needed {
        return Err(Error::BufferTooSmall { needed, given: cap });
    }
    if needed == 0 {
        return Ok(&mut []);
    }
    aligned(p, what)?;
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
    needed_out: *mut usize,
    what: &'static str,
    values: impl IntoIterator<Item = T>,
) -> Result<()> {
    let dst = output(p, cap, needed, needed_out, what)?;
    for (d, v) in dst.iter_mut().zip(values) {
        *d = v;
    }
    Ok(())
}

/// Copy a plain caller-allocated struct whose first field is `size_t
/// struct_size`, set by the caller to `sizeof` the struct it was compiled with.
/// Only the first `min(struct_size, size_of::<T>())` bytes are written (and
/// `struct_size` itself is left as it is), so a caller built against an older,
/// shorter layout gets the fields it knows and a newer one keeps its extra
/// fields untouched. `struct_size` below `min` (e.g. 0: not set) is refused.
///
/// # Safety
/// `out` must point to a writable struct of at least its own `struct_size` bytes.
pub(crate) unsafe fn write_sized<T: Copy>(
    out: *mut T,
    min: usize,
    what: &'static str,
    value: T,
) -> Result<()> {
    let given = struct_size(out, min, what)?;
    let head = std::mem::size_of::<usize>();
    let n = given.min(std::mem::size_of::<T>());
    let src = std::ptr::addr_of!(value).cast::<u8>();
    std::ptr::copy_nonoverlapping(src.add(head), out.cast::<u8>().add(head), n - head);
    Ok(())
}

/// The caller's `struct_size` of a sized struct (see [`write_sized`]), refused
/// below `min`.
///
/// # Safety
/// As [`write_sized`].
pub(crate) unsafe fn struct_size<T>(out: *mut T, min: usize, what: &'static str) -> Result<usize> {
    out_ptr(out, what)?;
    let given = out.cast::<usize>().read();
    if given < min {
        return Err(Error::InvalidArgument(format!(
            "{what}->struct_size is {given}: set it to sizeof the struct ({min} or more)"
        )));
    }
    Ok(given)
}

/// Check an out-pointer before doing any work.
pub(crate) fn out_ptr<T>(p: *mut T, what: &'static str) -> Result<()> {
    aligned(p, what)
}
