//! Command line: one sub-command, its options and positional arguments.
//! Options may come in any order; the preset is applied before any single
//! parameter, whatever their order on the line.

use crate::fail::{usage, Fail, Res};
use crate::io::WriteOptions;
use lexopt::prelude::*;
use meshseal::{Normalization, Params, Precision, Primitives};
use std::ffi::OsString;
use std::path::PathBuf;

pub enum Command {
    Help(Option<String>),
    Version,
    Keygen { out: PathBuf, force: bool },
    Seal(SealArgs),
    Verify(VerifyArgs),
    Info { input: PathBuf, json: bool },
    Demo { out: PathBuf, level: u32 },
}

pub struct SealArgs {
    pub key: PathBuf,
    pub input: PathBuf,
    pub output: PathBuf,
    pub params: Params,
    pub json: bool,
    pub write: WriteOptions,
    /// Bytes to embed (--payload-hex or --payload-file).
    pub payload: Vec<u8>,
    /// A fixed seal identity (--identity HEX), for reproducible tests.
    pub identity: Option<u64>,
}

pub struct VerifyArgs {
    pub key: PathBuf,
    pub input: PathBuf,
    pub report: Option<PathBuf>,
    pub map: Option<PathBuf>,
    pub png: Option<PathBuf>,
    pub png_size: u32,
    pub params: Params,
    pub json: bool,
    pub write: WriteOptions,
}

pub const USAGE: &str = "\
meshseal: fragile watermarking of semi-regular triangle meshes (Wang et al. 2008)

usage:
  meshseal keygen --out KEY [--force]
  meshseal seal   --key KEY [PARAMS] [--json] IN OUT
  meshseal verify --key KEY [PARAMS] [--json] [--report R.json] [--map MAP.ply] [--png IMG.png] IN
  meshseal info   [--json] IN
  meshseal demo   [--out DIR] [--level N]
  meshseal help [COMMAND] | --version

Mesh files: .off (OFF/COFF), .obj, .ply (ascii or binary).
Exit status of verify: 0 authentic, 1 tampered (an invalid edge, broken
subdivision connectivity, a structure change, or a wrong key or settings),
3 indeterminate (nothing invalid, but the stored precision cannot carry the
seal where the mesh now is), 2 bad input or usage (also a closed or full
standard output). Other commands: 0 ok, 1 not semi-regular (info) or a demo
row not as expected, 2 bad input or usage. With --json, one JSON object is
printed, also for errors: {\"error\": {\"kind\": \"usage\"|\"input\"|\"output\",
\"message\": ...}}.";

const PARAMS_HELP: &str = "\
parameters (the verifier must use the sealer's):
  --preset calibrated|paper   starting values (default calibrated: the keyed code book;
                              paper = Wang et al. 2008 as published, forgeable, not
                              float32-safe)
  --precision f32|f64|digits:N  precision of the sealed file (default f32, what OpenMesh
                              and MeshLab store; digits:N for text with N significant
                              digits, 6..17, e.g. digits:6 for OpenMesh's default write;
                              refused where the grid is too coarse: see docs/PRECISION.md)
  --translation-budget T      keyed: stay decidable when moved up to T diagonals (default 2)
  --primitives 2|3            theta and r (the paper), or also the azimuth phi
  --symbols M                 number of symbols, 2..=256
  --step-theta DEG            D_theta in degrees
  --step-r X                  D_r (in units of the normalising length)
  --step-phi DEG              D_phi in degrees (3 primitives)
  --step-levels N             the seal may halve the steps up to N-1 times to fit the mesh
                              (calibrated 8, paper 1)
  --threads N                 threads for the per-edge work (0 = all cores, the default)
  --alpha-theta A             compensation factors in [0.5, 1]
  --alpha-r A
  --alpha-phi A
  --bins N                    dither look-up table size
  --gr-min X, --gr-max X      range of the bin index gr
  --normalization edge|local  r = |c| / |e| (paper) or / local mean coarse edge length
  --r-floor X                 smallest r the seal produces
  --strict                    no precision-aware tolerance when verifying
  --tolerance-factor X        roundings of a coordinate the verifier tolerates";

pub fn help(command: Option<&str>) -> String {
    match command {
        Some("keygen") => "\
meshseal keygen --out KEY [--force]
  Write a fresh 32-byte secret from the OS random source to KEY as one line of
  hex, created with mode 0600. Refuses to replace an existing file unless
  --force is given. The secret is never printed."
            .into(),
        Some("seal") => format!(
            "\
meshseal seal --key KEY [PARAMS] [--payload-hex H | --payload-file F] [--json]
              [--ply-ascii] IN OUT
  Seal the semi-regular mesh IN and write OUT (format from its extension:
  .off, .obj or .ply) at --precision. Prints the coarse edges sealed, the
  distortion (displacement over the bounding-box diagonal), the precision and
  translation budget sealed for, the cell size and the estimated sensitivity,
  and the seal's identity; --json prints the same as JSON. --payload-hex or
  --payload-file embeds up to 256 bytes that verify returns. --ply-ascii writes
  an ascii PLY (default binary little endian).

{PARAMS_HELP}"
        ),
        Some("verify") => format!(
            "\
meshseal verify --key KEY [PARAMS] [--json] [--report R.json] [--map MAP.ply]
                [--png IMG.png] [--png-size PX] [--ply-ascii] IN
  Verify IN blindly. Exit status 0 when every coarse edge is decided valid
  (authentic), 1 when tampering was found, 3 when nothing is invalid but some
  edges are undecidable (indeterminate: the stored precision cannot carry the
  seal where the mesh now is), 2 on bad input. The mode the mesh was sealed
  with (precision, budget, identity, payload) is read from the mesh itself.
  --report writes the JSON report, --json prints it; --map writes the mesh with
  vertex colours (white valid, red invalid, yellow undecidable); --png draws
  that map from four viewpoints, PX pixels each (default 400).

{PARAMS_HELP}"
        ),
        Some("info") => "\
meshseal info [--json] IN
  Vertex, face and coarse-edge counts, components, boundary loops, genus, and
  whether the mesh is semi-regular (and why not). Exit status 0 when it is, 1
  when it is not, 2 when the file cannot be read."
            .into(),
        Some("demo") => "\
meshseal demo [--out DIR] [--level N]
  Build a bumpy subdivided icosphere (level N, default 6: 40962 vertices),
  seal it, and verify it after a similarity transform with a vertex and face
  shuffle stored at f32, a local noise patch, a local deformation and a local
  smoothing step. Prints one row per case and writes the meshes, maps and PNGs
  into DIR (default ./meshseal-demo). Exit status 0 when every row is as
  expected."
            .into(),
        _ => USAGE.into(),
    }
}

/// Parse everything after the program name.
pub fn parse(args: impl IntoIterator<Item = OsString>) -> Res<Command> {
    let mut p = lexopt::Parser::from_args(args);
    let cmd = match p.next().map_err(lex)? {
        None => return Ok(Command::Help(None)),
        Some(Short('h')) | Some(Long("help")) => return Ok(Command::Help(None)),
        Some(Short('V')) | Some(Long("version")) => return Ok(Command::Version),
        Some(Value(v)) => v.string().map_err(lex)?,
        Some(other) => {
            return usage(format!(
                "{} before the command (see 'meshseal help')",
                other.unexpected()
            ))
        }
    };
    match cmd.as_str() {
        "help" => Ok(Command::Help(p.next().map_err(lex)?.and_then(
            |a| match a {
                Value(v) => v.into_string().ok(),
                _ => None,
            },
        ))),
        "keygen" => keygen(&mut p),
        "seal" => seal(&mut p),
        "verify" => verify(&mut p),
        "info" => info(&mut p),
        "demo" => demo(&mut p),
        other => usage(format!("unknown command '{other}' (see 'meshseal help')")),
    }
}

fn lex(e: lexopt::Error) -> Fail {
    Fail::Usage(format!("{e}"))
}

/// A usage error that says where the command's help is.
fn bad<T>(cmd: &str, msg: impl std::fmt::Display) -> Res<T> {
    usage(format!("{cmd}: {msg} (see 'meshseal help {cmd}')"))
}

fn keygen(p: &mut lexopt::Parser) -> Res<Command> {
    let (mut out, mut force) = (None, false);
    while let Some(arg) = p.next().map_err(lex)? {
        match arg {
            Long("out") | Short('o') => out = Some(p.value().map_err(lex)?.into()),
            Long("force") | Short('f') => force = true,
            Long("help") | Short('h') => return Ok(Command::Help(Some("keygen".into()))),
            other => return bad("keygen", other.unexpected()),
        }
    }
    match out {
        Some(out) => Ok(Command::Keygen { out, force }),
        None => bad("keygen", "--out KEY is required"),
    }
}

fn seal(p: &mut lexopt::Parser) -> Res<Command> {
    let mut key = None;
    let mut params = ParamArgs::default();
    let mut pos: Vec<PathBuf> = Vec::new();
    let (mut json, mut write) = (false, WriteOptions::default());
    let mut payload: Option<Vec<u8>> = None;
    let mut identity: Option<u64> = None;
    while let Some(arg) = p.next().map_err(lex)? {
        match arg {
            Long(n) if ParamArgs::is_param(n) => {
                let n = n.to_string();
                params.take(&n, p)?;
            }
            Long("key") | Short('k') => key = Some(p.value().map_err(lex)?.into()),
            Long("json") => json = true,
            Long("ply-ascii") => write.ply_ascii = true,
            Long("identity") => {
                let v = p.value().map_err(lex)?.string().map_err(lex)?;
                identity = Some(u64::from_str_radix(v.trim(), 16).or_else(|_| {
                    bad(
                        "seal",
                        format!("--identity: '{v}' is not 1 to 16 hex digits"),
                    )
                })?);
            }
            Long(opt @ ("payload-hex" | "payload-file")) => {
                if payload.is_some() {
                    return bad("seal", "give one of --payload-hex and --payload-file");
                }
                let is_hex = opt == "payload-hex";
                let v = p.value().map_err(lex)?;
                payload = Some(if is_hex {
                    let h = v.string().map_err(lex)?;
                    parse_hex(&h).or_else(|m| bad("seal", format!("--payload-hex: {m}")))?
                } else {
                    let path = PathBuf::from(v);
                    std::fs::read(&path).or_else(|e| {
                        bad("seal", format!("--payload-file: {}: {e}", path.display()))
                    })?
                });
            }
            Long("help") | Short('h') => return Ok(Command::Help(Some("seal".into()))),
            Value(v) => pos.push(v.into()),
            other => return bad("seal", other.unexpected()),
        }
    }
    let Some(key) = key else {
        return bad("seal", "--key KEY is required");
    };
    let [input, output]: [PathBuf; 2] = pos.try_into().or_else(|v: Vec<PathBuf>| {
        bad(
            "seal",
            format!("expected IN and OUT, got {} file names", v.len()),
        )
    })?;
    let params = params.build().or_else(|m| bad("seal", m))?;
    let payload = payload.unwrap_or_default();
    if payload.len() > meshseal::identity::MAX_PAYLOAD {
        return bad(
            "seal",
            format!(
                "the payload is {} bytes; at most {}",
                payload.len(),
                meshseal::identity::MAX_PAYLOAD
            ),
        );
    }
    Ok(Command::Seal(SealArgs {
        key,
        input,
        output,
        params,
        json,
        write,
        payload,
        identity,
    }))
}

fn parse_hex(h: &str) -> Result<Vec<u8>, String> {
    let h = h.trim();
    if h.len() % 2 != 0 {
        return Err(format!("'{h}' has an odd number of digits"));
    }
    (0..h.len() / 2)
        .map(|i| {
            u8::from_str_radix(h.get(2 * i..2 * i + 2).unwrap_or("zz"), 16)
                .map_err(|_| format!("'{h}' is not hexadecimal"))
        })
        .collect()
}

fn verify(p: &mut lexopt::Parser) -> Res<Command> {
    let mut key = None;
    let mut params = ParamArgs::default();
    let mut pos: Vec<PathBuf> = Vec::new();
    let (mut report, mut map, mut png, mut png_size) = (None, None, None, 400u32);
    let (mut json, mut write) = (false, WriteOptions::default());
    while let Some(arg) = p.next().map_err(lex)? {
        match arg {
            Long(n) if ParamArgs::is_param(n) => {
                let n = n.to_string();
                params.take(&n, p)?;
            }
            Long("key") | Short('k') => key = Some(p.value().map_err(lex)?.into()),
            Long("report") => report = Some(p.value().map_err(lex)?.into()),
            Long("map") => map = Some(p.value().map_err(lex)?.into()),
            Long("png") => png = Some(p.value().map_err(lex)?.into()),
            Long("png-size") => {
                png_size = p.value().map_err(lex)?.parse().map_err(lex)?;
                if !(16..=4096).contains(&png_size) {
                    return bad("verify", "--png-size must be between 16 and 4096");
                }
            }
            Long("json") => json = true,
            Long("ply-ascii") => write.ply_ascii = true,
            Long("help") | Short('h') => return Ok(Command::Help(Some("verify".into()))),
            Value(v) => pos.push(v.into()),
            other => return bad("verify", other.unexpected()),
        }
    }
    let Some(key) = key else {
        return bad("verify", "--key KEY is required");
    };
    let [input]: [PathBuf; 1] = pos.try_into().or_else(|v: Vec<PathBuf>| {
        bad("verify", format!("expected one IN file, got {}", v.len()))
    })?;
    let params = params.build().or_else(|m| bad("verify", m))?;
    Ok(Command::Verify(VerifyArgs {
        key,
        input,
        report,
        map,
        png,
        png_size,
        params,
        json,
        write,
    }))
}

fn info(p: &mut lexopt::Parser) -> Res<Command> {
    let (mut input, mut json) = (None, false);
    while let Some(arg) = p.next().map_err(lex)? {
        match arg {
            Long("json") => json = true,
            Long("help") | Short('h') => return Ok(Command::Help(Some("info".into()))),
            Value(v) if input.is_none() => input = Some(v.into()),
            other => return bad("info", other.unexpected()),
        }
    }
    match input {
        Some(input) => Ok(Command::Info { input, json }),
        None => bad("info", "expected an IN file"),
    }
}

fn demo(p: &mut lexopt::Parser) -> Res<Command> {
    let (mut out, mut level) = (PathBuf::from("meshseal-demo"), 6u32);
    while let Some(arg) = p.next().map_err(lex)? {
        match arg {
            Long("out") | Short('o') => out = p.value().map_err(lex)?.into(),
            Long("level") => {
                level = p.value().map_err(lex)?.parse().map_err(lex)?;
                if !(2..=7).contains(&level) {
                    return bad("demo", "--level must be between 2 and 7");
                }
            }
            Long("help") | Short('h') => return Ok(Command::Help(Some("demo".into()))),
            other => return bad("demo", other.unexpected()),
        }
    }
    Ok(Command::Demo { out, level })
}

/// The parameter options, collected first and applied over the preset.
#[derive(Default)]
struct ParamArgs {
    preset: Option<String>,
    sets: Vec<(&'static str, String)>,
}

const PARAM_OPTIONS: [&str; 19] = [
    "translation-budget",
    "threads",
    "step-levels",
    "precision",
    "primitives",
    "symbols",
    "step-theta",
    "step-r",
    "step-phi",
    "alpha-theta",
    "alpha-r",
    "alpha-phi",
    "bins",
    "gr-min",
    "gr-max",
    "normalization",
    "r-floor",
    "tolerance-factor",
    "strict",
];

impl ParamArgs {
    fn is_param(name: &str) -> bool {
        name == "preset" || PARAM_OPTIONS.contains(&name)
    }

    /// Record option `--name` (and its value); `name` passed [`Self::is_param`].
    fn take(&mut self, name: &str, p: &mut lexopt::Parser) -> Res<()> {
        if name == "preset" {
            self.preset = Some(p.value().map_err(lex)?.string().map_err(lex)?);
            return Ok(());
        }
        let known = PARAM_OPTIONS
            .iter()
            .find(|o| **o == name)
            .expect("checked by is_param");
        let value = if *known == "strict" {
            String::new()
        } else {
            p.value().map_err(lex)?.string().map_err(lex)?
        };
        self.sets.push((known, value));
        Ok(())
    }

    /// The parameters, validated; the error names the option.
    fn build(self) -> Result<Params, String> {
        let mut params = match self.preset.as_deref() {
            None | Some("calibrated") => Params::calibrated(),
            Some("paper") => Params::paper(),
            Some(other) => {
                return Err(format!(
                    "--preset: '{other}' is not 'calibrated' or 'paper'"
                ))
            }
        };
        // The tool's default is float32 files whatever the preset, on every core
        // (the results do not depend on the thread count).
        params.target_precision = Precision::F32;
        params.threads = 0;
        for (name, v) in &self.sets {
            let num = || {
                v.parse::<f64>()
                    .map_err(|_| format!("--{name}: '{v}' is not a number"))
            };
            let int = || {
                v.parse::<u32>()
                    .map_err(|_| format!("--{name}: '{v}' is not a non-negative integer"))
            };
            match *name {
                "precision" => {
                    params.target_precision = match v.as_str() {
                        "f32" | "float" | "float32" => Precision::F32,
                        "f64" | "double" | "float64" => Precision::F64,
                        d => match d.strip_prefix("digits:").map(str::parse::<u8>) {
                            Some(Ok(n)) if (6..=17).contains(&n) => Precision::Digits(n),
                            _ => {
                                return Err(format!(
                            "--precision: '{v}' is not 'f32', 'f64' or 'digits:N' (6 <= N <= 17)"
                        ))
                            }
                        },
                    }
                }
                "primitives" => {
                    params.primitives = match v.as_str() {
                        "2" => Primitives::Two,
                        "3" => Primitives::Three,
                        _ => return Err(format!("--primitives: '{v}' is not 2 or 3")),
                    }
                }
                "normalization" => {
                    params.normalization = match v.as_str() {
                        "edge" | "edge-length" => Normalization::EdgeLength,
                        "local" | "local-mean" => Normalization::LocalMean,
                        _ => {
                            return Err(format!("--normalization: '{v}' is not 'edge' or 'local'"))
                        }
                    }
                }
                "symbols" => params.symbols = int()?,
                "bins" => params.bins = int()?,
                "step-levels" => params.step_levels = int()?,
                "threads" => params.threads = int()?,
                "step-theta" => params.step_theta_deg = num()?,
                "step-r" => params.step_r = num()?,
                "step-phi" => params.step_phi_deg = num()?,
                "alpha-theta" => params.alpha_theta = num()?,
                "alpha-r" => params.alpha_r = num()?,
                "alpha-phi" => params.alpha_phi = num()?,
                "gr-min" => params.gr_min = num()?,
                "gr-max" => params.gr_max = num()?,
                "r-floor" => params.r_floor = num()?,
                "tolerance-factor" => params.tolerance_factor = num()?,
                "translation-budget" => params.translation_budget = num()?,
                "strict" => params.precision_aware = false,
                _ => unreachable!("every PARAM_OPTIONS entry is handled"),
            }
        }
        params.validate().map_err(|e| e.to_string())?;
        Ok(params)
    }
}
