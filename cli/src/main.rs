//! `meshseal`: seal semi-regular meshes with a fragile watermark, verify them
//! and locate tampering. See cli/README.md for commands, formats and exit codes.

use meshseal_cli::args::{self, Command};
use meshseal_cli::fail::{self, Fail};
use meshseal_cli::{commands, demo};
use std::process::ExitCode;

fn main() -> ExitCode {
    let result = args::parse(std::env::args_os().skip(1)).and_then(run);
    match result {
        Ok(code) => ExitCode::from(code),
        Err(Fail::Usage(m)) => {
            eprintln!("meshseal: usage error: {m}");
            ExitCode::from(2)
        }
        Err(Fail::Input(m)) => {
            eprintln!("meshseal: error: {m}");
            ExitCode::from(2)
        }
    }
}

fn run(cmd: Command) -> fail::Res<u8> {
    match cmd {
        Command::Help(c) => {
            println!("{}", args::help(c.as_deref()));
            Ok(0)
        }
        Command::Version => {
            println!(
                "meshseal {} (library {})",
                env!("CARGO_PKG_VERSION"),
                meshseal::VERSION
            );
            Ok(0)
        }
        Command::Keygen { out, force } => commands::keygen(&out, force),
        Command::Seal(a) => commands::seal(&a),
        Command::Verify(a) => commands::verify(&a),
        Command::Info { input, json } => commands::info(&input, json),
        Command::Demo { out, level } => demo::run(&out, level),
    }
}
