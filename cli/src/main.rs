//! `meshseal`: seal semi-regular meshes with a fragile watermark, verify them
//! and locate tampering. See cli/README.md for commands, formats and exit codes.

use meshseal_cli::args::{self, Command};
use meshseal_cli::fail::{self, Fail};
use meshseal_cli::{commands, demo, out, outln};
use std::process::ExitCode;

fn main() -> ExitCode {
    let argv: Vec<std::ffi::OsString> = std::env::args_os().skip(1).collect();
    if argv.is_empty() {
        // No command: the usage, as an error (a script that forgot its
        // arguments must not look successful).
        out::warn(args::USAGE);
        return ExitCode::from(2);
    }
    // Decided before parsing, so that a usage error answers in JSON too.
    let json = argv.iter().any(|a| a == "--json");
    match args::parse(argv).and_then(run) {
        Ok(code) => ExitCode::from(code),
        // The reader of stdout went away (`| head -1`): nothing to tell it.
        Err(Fail::Closed) => ExitCode::from(2),
        Err(f) => {
            out::warn(&match &f {
                Fail::Usage(m) => format!("meshseal: usage error: {m}"),
                m => format!("meshseal: error: {m}"),
            });
            if json {
                let _ = out::write(&f.json().pretty());
            }
            ExitCode::from(2)
        }
    }
}

fn run(cmd: Command) -> fail::Res<u8> {
    match cmd {
        Command::Help(c) => {
            outln!("{}", args::help(c.as_deref()));
            Ok(0)
        }
        Command::Version => {
            outln!(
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
