//! The CLI's PLY reader on arbitrary bytes: no panic, no hang, no
//! allocation by a declared count (run with -malloc_limit_mb); a mesh it
//! returns is self-consistent and survives a write-read round trip.
#![no_main]

use libfuzzer_sys::fuzz_target;
use meshseal_cli::io::Format;

fuzz_target!(|data: &[u8]| {
    meshseal_fuzz::check_reader(data, Format::Ply);
});
