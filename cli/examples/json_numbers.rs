//! The CLI's JSON numbers for doubles given as 16 hex digits of their bits, one per
//! line on stdin; one number per line on stdout. scripts/meshlab.sh compares them
//! with the MeshLab plugin's formatter (plugins/meshlab/json_number.hpp, through
//! `meshtool json-numbers`), so that the plugin's report can equal `verify --json`
//! byte for byte.
//!
//! ```sh
//! cargo run --release -p meshseal-cli --example json_numbers < bits.txt
//! ```

use meshseal_cli::json::Json;
use std::io::{BufRead, Write};

fn main() {
    let stdin = std::io::stdin();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for (n, line) in stdin.lock().lines().enumerate() {
        let line = line.expect("stdin");
        let bits = u64::from_str_radix(line.trim(), 16)
            .unwrap_or_else(|_| panic!("line {}: not 16 hex digits: {line}", n + 1));
        // pretty() ends the value with a newline.
        out.write_all(Json::Num(f64::from_bits(bits)).pretty().as_bytes())
            .expect("stdout");
    }
}
