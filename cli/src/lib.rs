//! The modules of the `meshseal` tool, as a library so that examples (the
//! tamper evaluation, `cargo run -p meshseal-cli --example evaluate`) can reuse
//! the file readers and writers and the renderer. The binary is src/main.rs.

#[macro_use]
pub mod out;

pub mod args;
pub mod commands;
pub mod demo;
pub mod fail;
pub mod io;
pub mod json;
pub mod progress;
pub mod render;
