//! Where the whole-process time of `meshseal verify` goes (issue 14), against
//! a whole-process OpenMesh read of the same file.
//!
//! ```sh
//! cargo run --release --example bench -- --sizes 1m --runs 1 --keep-ply DIR
//! printf '2a%.0s' $(seq 32) > DIR/key; chmod 600 DIR/key
//! cargo build --release -p meshseal-cli --bins --examples
//! target/release/examples/whole_process DIR/1m.ply DIR/key [--runs N] [--exe PATH] [--openmesh PATH] [-- VERIFY OPTIONS]
//! ```
//!
//! Each round runs, one after the other: the tool (`meshseal verify --key
//! KEY FILE`, default `target/release/meshseal` beside this example), the
//! OpenMesh reader the bench builds (`target/openmesh_read/openmesh_read FILE
//! 1`, skipped when absent), and this program in a child process doing what
//! `commands::verify` does, phase by phase, with the process CPU time (user
//! and system, every thread) after each phase. Whole-process times are the
//! children's user and system time (`getrusage(RUSAGE_CHILDREN)`): wall time
//! on the shared machine moves by 2x. Medians of N rounds (default 7).

use meshseal_cli::args::{self, Command};
use meshseal_cli::{commands, io};
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Stdio;

fn process_cpu_ms() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: valid pointer to a timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 * 1e3 + ts.tv_nsec as f64 * 1e-6
}

/// User + system ms of every terminated and waited-for child so far.
fn children_cpu_ms() -> f64 {
    // SAFETY: getrusage fills the zeroed struct.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut ru) };
    let ms = |t: libc::timeval| t.tv_sec as f64 * 1e3 + t.tv_usec as f64 * 1e-3;
    ms(ru.ru_utime) + ms(ru.ru_stime)
}

/// The phases of `commands::verify` (text report, no map), in this process.
const PHASES: [&str; 7] = [
    "start-up (to main)",
    "read key",
    "read file (io::read_mesh)",
    "Mesh::new (commands::mesh_from_raw)",
    "verify (library)",
    "report (text)",
    "drop mesh and report",
];

fn phases(argv: Vec<OsString>) {
    let mut t = vec![process_cpu_ms()];
    let Ok(Command::Verify(a)) = args::parse(argv) else {
        panic!("--phases takes the arguments of 'meshseal verify'")
    };
    let keys = commands::load_key(&a.key).unwrap();
    t.push(process_cpu_ms());
    let name = a.input.display().to_string();
    let raw = io::read_mesh(&a.input).unwrap();
    t.push(process_cpu_ms());
    let mesh = commands::mesh_from_raw(raw, &name).unwrap();
    t.push(process_cpu_ms());
    let r = meshseal::verify_with_progress(&mesh, &keys, &a.params, &mut |_| true).unwrap();
    t.push(process_cpu_ms());
    commands::print_report(&r, &name).unwrap();
    t.push(process_cpu_ms());
    drop((mesh, r));
    t.push(process_cpu_ms());
    let deltas: Vec<String> = std::iter::once(t[0])
        .chain(t.windows(2).map(|w| w[1] - w[0]))
        .map(|d| format!("{d:.2}"))
        .collect();
    eprintln!("PHASES {}", deltas.join(" "));
}

/// Runs `cmd`; its user + system ms, and its stderr.
fn timed(cmd: &mut std::process::Command) -> (f64, String) {
    let before = children_cpu_ms();
    let out = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .expect("the program runs");
    let ms = children_cpu_ms() - before;
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        out.status.code().is_some_and(|c| c != 2 && c != 101),
        "{cmd:?} failed: {err}"
    );
    (ms, err)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let mut argv: Vec<OsString> = std::env::args_os().skip(1).collect();
    if argv.first().is_some_and(|a| a == "--phases") {
        return phases(argv.split_off(1));
    }
    let here = std::env::current_exe().unwrap();
    let release = here.parent().unwrap().parent().unwrap().to_path_buf();
    let mut exe = release.join("meshseal");
    let mut openmesh = release.join("../openmesh_read/openmesh_read");
    let mut runs = 7usize;
    let mut positional: Vec<PathBuf> = Vec::new();
    let mut extra: Vec<OsString> = Vec::new();
    let mut it = argv.into_iter();
    while let Some(a) = it.next() {
        match a.to_str() {
            Some("--runs") => {
                runs = it
                    .next()
                    .and_then(|v| v.into_string().ok()?.parse().ok())
                    .expect("--runs N")
            }
            Some("--exe") => exe = it.next().expect("--exe PATH").into(),
            Some("--openmesh") => openmesh = it.next().expect("--openmesh PATH").into(),
            Some("--") => extra.extend(it.by_ref()),
            _ => positional.push(a.into()),
        }
    }
    let [file, key] = &positional[..] else {
        panic!("usage: whole_process FILE KEY [--runs N] [--exe PATH] [--openmesh PATH] [-- VERIFY OPTIONS]")
    };
    assert!(
        exe.exists(),
        "{}: build it (cargo build --release -p meshseal-cli --bins)",
        exe.display()
    );
    let verify_args = |cmd: &mut std::process::Command| {
        cmd.arg("verify")
            .arg("--key")
            .arg(key)
            .args(&extra)
            .arg(file);
    };
    let have_openmesh = openmesh.exists();
    let (mut tool, mut om, mut ph) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..runs {
        let mut c = std::process::Command::new(&exe);
        verify_args(&mut c);
        tool.push(timed(&mut c).0);
        if have_openmesh {
            om.push(timed(std::process::Command::new(&openmesh).arg(file).arg("1")).0);
        }
        let mut c = std::process::Command::new(&here);
        c.arg("--phases");
        verify_args(&mut c);
        let (whole, err) = timed(&mut c);
        let line = err
            .lines()
            .find_map(|l| l.strip_prefix("PHASES "))
            .expect("the phases");
        let mut v: Vec<f64> = line.split(' ').map(|x| x.parse().unwrap()).collect();
        // What is left after main returns: exit, the kernel's teardown.
        let sum: f64 = v.iter().sum();
        v.push(whole - sum);
        v.push(whole);
        ph.push(v);
    }
    let size = std::fs::metadata(file).map_or(0, |m| m.len());
    println!(
        "{} ({:.1} MB), {runs} rounds; medians of user + system CPU ms\n",
        Path::new(file).display(),
        size as f64 / 1e6
    );
    let t = median(tool);
    println!("| process | CPU ms |");
    println!("|---|---:|");
    println!("| `meshseal verify` | {t:.0} |");
    if have_openmesh {
        let o = median(om);
        println!("| OpenMesh read (`openmesh_read FILE 1`) | {o:.0} |");
        println!("| ratio (target <= 0.5) | {:.2} |", t / o);
    } else {
        println!("| OpenMesh read | n/a ({} absent) |", openmesh.display());
    }
    println!("\n| phase of `meshseal verify` (this program, same steps) | CPU ms | share |");
    println!("|---|---:|---:|");
    let col = |k: usize| median(ph.iter().map(|v| v[k]).collect());
    let whole = col(PHASES.len() + 1);
    for (k, name) in PHASES
        .iter()
        .chain(["exit (after main)", "whole process"].iter())
        .enumerate()
    {
        let m = col(k);
        println!("| {name} | {m:.1} | {:.1}% |", 100.0 * m / whole);
    }
    // Every phase but the library's verify, exit included.
    let ours: f64 = (0..=PHASES.len()).filter(|&k| k != 4).map(col).sum();
    println!(
        "\nOutside the library's verify (sum of the other medians): {ours:.0} ms ({:.1}%); reading the file: {:.1} ms ({:.0} MB/s)",
        100.0 * ours / whole,
        col(2),
        size as f64 / 1e3 / col(2)
    );
}
