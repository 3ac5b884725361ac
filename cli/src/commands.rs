//! The sub-commands. Each returns the exit status (0 or 1); failures are a
//! [`Fail`] (status 2).

use crate::args::{SealArgs, VerifyArgs};
use crate::fail::{Fail, Res};
use crate::io::{self, Format, MeshOut, RawMesh, Stored, WriteOptions};
use crate::json::Json;
use crate::render;
use meshseal::{
    DamageReason, EdgeState, Error, KeySet, Mesh, Precision, Primitives, Report, SealStats, Verdict,
};
use std::io::Write as _;
use std::path::Path;

pub const VALID_COLOR: [u8; 3] = [255, 255, 255];
pub const INVALID_COLOR: [u8; 3] = [230, 25, 25];
/// Undecidable vertices: the stored precision cannot carry the seal there.
pub const UNDECIDABLE_COLOR: [u8; 3] = [240, 200, 40];

/// Exit status of a verdict: 0 authentic, 1 tampered, 3 indeterminate.
pub fn verdict_status(v: Verdict) -> u8 {
    match v {
        Verdict::Authentic => 0,
        Verdict::Tampered => 1,
        Verdict::Indeterminate => 3,
    }
}

pub fn verdict_name(v: Verdict) -> &'static str {
    match v {
        Verdict::Authentic => "authentic",
        Verdict::Tampered => "tampered",
        Verdict::Indeterminate => "indeterminate",
    }
}

pub fn stored_of(p: Precision) -> Stored {
    match p {
        Precision::F32 => Stored::F32,
        // Text precisions: the shortest round-trip float of an N-digit value
        // has at most N digits.
        Precision::F64 | Precision::Digits(_) => Stored::F64,
    }
}

pub fn precision_name(p: Precision) -> String {
    p.name()
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

pub fn primitives_count(p: Primitives) -> i64 {
    match p {
        Primitives::Two => 2,
        Primitives::Three => 3,
    }
}

/// Read a mesh file and build the library's mesh at the file's storage precision.
pub fn load_mesh(path: &Path) -> Res<Mesh> {
    let raw = io::read_mesh(path)?;
    mesh_from_raw(raw, &path.display().to_string())
}

pub fn mesh_from_raw(mut raw: RawMesh, name: &str) -> Res<Mesh> {
    let precision = match raw.stored() {
        Stored::F32 => Precision::F32,
        Stored::F64 => Precision::F64,
    };
    let lines = RawMesh {
        face_lines: raw.face_lines.take(),
        ..RawMesh::default()
    };
    Mesh::new(
        std::mem::take(&mut raw.positions),
        std::mem::take(&mut raw.triangles),
        precision,
    )
    .map_err(|e| {
        let at = match &e {
            Error::IndexOutOfRange { triangle: t, .. } | Error::DegenerateFace { triangle: t } => {
                lines.face_position(name, *t)
            }
            Error::DuplicateFace { second, .. } => lines.face_position(name, *second),
            _ => name.to_string(),
        };
        Fail::Input(format!("{at}: {e}"))
    })
}

/// Read a key file (one line of 64 hex digits).
pub fn load_key(path: &Path) -> Res<KeySet> {
    let name = path.display();
    let mut bytes = std::fs::read(path).map_err(|e| format!("{name}: cannot read the key: {e}"))?;
    let keys = std::str::from_utf8(&bytes)
        .map_err(|_| Error::InvalidKey("not text".into()))
        .and_then(KeySet::from_hex)
        .map_err(|e| format!("{name}: {e}"));
    // The file's copy of the secret should not outlive its use.
    for b in bytes.iter_mut() {
        // SAFETY: `b` is a valid, exclusive reference into `bytes`.
        unsafe { std::ptr::write_volatile(b, 0) };
    }
    let keys = keys?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        if let Ok(meta) = std::fs::metadata(path) {
            if meta.permissions().mode() & 0o077 != 0 {
                crate::out::warn(&format!(
                    "meshseal: warning: {name} is readable by other users (chmod 600 {name})"
                ));
            }
        }
    }
    Ok(keys)
}

pub fn keygen(out: &Path, force: bool) -> Res<u8> {
    let name = out.display().to_string();
    let keys = KeySet::generate().map_err(|e| format!("{name}: {e}"))?;
    let mut line = keys.to_hex().into_bytes();
    line.push(b'\n');
    let result = write_secret(out, &line, force);
    for b in line.iter_mut() {
        // SAFETY: `b` is a valid, exclusive reference into `line`.
        unsafe { std::ptr::write_volatile(b, 0) };
    }
    result?;
    outln!("wrote a new 32-byte key to {name} (mode 0600); keep it secret");
    Ok(0)
}

/// Create the key file with mode 0600 from the start (never world-readable for
/// an instant). Without `force`, O_EXCL refuses an existing file; with it, a
/// new file is written beside it and renamed over it, so a failure never
/// leaves a half-written key behind.
pub fn write_secret(out: &Path, data: &[u8], force: bool) -> Res<()> {
    let name = out.display().to_string();
    let create = |p: &Path| {
        let mut o = std::fs::OpenOptions::new();
        o.write(true).create_new(true);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            o.mode(0o600);
        }
        o.open(p)
    };
    let write = |p: &Path| -> std::io::Result<()> {
        let mut f = create(p)?;
        f.write_all(data)?;
        f.sync_all()
    };
    if !force {
        return write(out).map_err(|e| {
            if e.kind() == std::io::ErrorKind::AlreadyExists {
                Fail::Input(format!("{name}: already exists; use --force to replace it"))
            } else {
                Fail::Input(format!("{name}: cannot create: {e}"))
            }
        });
    }
    let file_name = out
        .file_name()
        .ok_or_else(|| format!("{name}: not a file name"))?;
    let tmp = out.with_file_name(format!(
        ".{}.{}.tmp",
        file_name.to_string_lossy(),
        std::process::id()
    ));
    let r = write(&tmp).and_then(|_| std::fs::rename(&tmp, out));
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    r.map_err(|e| Fail::Input(format!("{name}: cannot write: {e}")))
}

fn check_output(path: &Path) -> Res<()> {
    match Format::from_path(path) {
        Some(_) => Ok(()),
        None => Err(Fail::Input(format!(
            "{}: unknown output format (use .off, .obj or .ply)",
            path.display()
        ))),
    }
}

pub fn seal(a: &SealArgs) -> Res<u8> {
    check_output(&a.output)?;
    let keys = load_key(&a.key)?;
    let name = a.input.display().to_string();
    let mut mesh = load_mesh(&a.input)?;
    let options = meshseal::SealOptions {
        payload: a.payload.clone(),
        identity: a.identity,
    };
    let mut bar = crate::progress::Bar::stderr("sealing");
    let stats = meshseal::seal_with_progress(&mut mesh, &keys, &a.params, &options, &mut |f| {
        bar.update(f)
    });
    bar.finish();
    let stats = stats.map_err(|e| format!("{name}: {e}"))?;
    let out = MeshOut {
        positions: mesh.positions(),
        triangles: mesh.triangles(),
        stored: stored_of(a.params.target_precision),
        colors: None,
    };
    io::write_mesh(&a.output, &out, a.write)?;
    if a.json {
        out!(
            "{}",
            seal_json(&stats, &name, &a.output.display().to_string()).pretty()
        );
    } else {
        outln!("sealed {name} -> {}", a.output.display());
        print_seal_stats(&stats)?;
    }
    Ok(0)
}

pub fn print_seal_stats(s: &SealStats) -> Res<()> {
    outln!(
        "  coarse edges sealed  {} ({} needed a second placement)",
        s.edges_sealed,
        s.edges_resealed
    );
    outln!(
        "  max displacement     {:.3e} of the bounding-box diagonal",
        s.max_displacement
    );
    outln!(
        "  rms displacement     {:.3e} of the bounding-box diagonal",
        s.rms_displacement
    );
    match s.scheme {
        meshseal::Scheme::Keyed => {
            outln!(
                "  sealed for {}, translation budget {} diagonal(s); cell {:.3e} of an edge's length (level {})",
                precision_name(s.precision),
                s.translation_budget,
                s.cell_size,
                s.step_level
            );
            if s.sensitivity.is_finite() {
                outln!(
                    "  sensitivity          {:.1e} of the diagonal (uniform noise of this amplitude per coordinate is flagged on at least 97% of the odd vertices, estimated from the cells)",
                    s.sensitivity
                );
            } else {
                outln!("  sensitivity          none (too few symbols: a random change lands in a valid cell too often for any noise to be flagged on 97% of the vertices)");
            }
            if s.anonymous {
                outln!("  identity             none (anonymous seal: the mesh is too small or too symmetric to carry one)");
            } else {
                outln!(
                    "  identity             {:016x} (header on {} of {} coarse edges)",
                    s.identity,
                    s.header_edges,
                    s.edges_sealed
                );
            }
            if s.payload_len > 0 {
                outln!(
                    "  payload              {} bytes (on {} coarse edges)",
                    s.payload_len,
                    s.payload_edges
                );
            }
            if s.edges_reach_limited > 0 {
                outln!(
                    "  reach-limited edges  {} (box grows fast with the coefficient: placed among the cells whose box fits)",
                    s.edges_reach_limited
                );
            }
            if s.symmetric_edges > 0 {
                outln!(
                    "  symmetric edges      {} (two candidate frames: a mirror of c is not told from c there)",
                    s.symmetric_edges
                );
            }
            if s.twin_edges_left > 0 {
                outln!(
                    "  twin edges left      {} of {} (their shapes read one another's code book: a keyless copy of a coefficient between them passes; {} moved apart)",
                    s.twin_edges_left,
                    s.edges_sealed,
                    s.twin_edges_separated
                );
            }
        }
        meshseal::Scheme::Paper => outln!(
            "  paper scheme, precision {}, {} primitives, steps theta {} deg, r {}",
            precision_name(s.precision),
            primitives_count(s.primitives),
            s.steps.theta_deg,
            s.steps.r
        ),
    }
    Ok(())
}

pub fn seal_json(s: &SealStats, input: &str, output: &str) -> Json {
    Json::obj(vec![
        ("input", Json::str(input)),
        ("output", Json::str(output)),
        ("edges_sealed", Json::uint(s.edges_sealed)),
        ("edges_resealed", Json::uint(s.edges_resealed)),
        ("edges_reach_limited", Json::uint(s.edges_reach_limited)),
        ("max_displacement", Json::Num(s.max_displacement)),
        ("rms_displacement", Json::Num(s.rms_displacement)),
        ("mean_displacement", Json::Num(s.mean_displacement)),
        ("diagonal", Json::Num(s.diagonal)),
        ("precision", Json::str(precision_name(s.precision))),
        ("primitives", Json::Int(primitives_count(s.primitives))),
        (
            "scheme",
            Json::str(match s.scheme {
                meshseal::Scheme::Keyed => "keyed",
                meshseal::Scheme::Paper => "paper",
            }),
        ),
        ("identity", Json::str(format!("{:016x}", s.identity))),
        ("anonymous", Json::Bool(s.anonymous)),
        ("translation_budget", Json::Num(s.translation_budget)),
        ("cell_size", Json::Num(s.cell_size)),
        ("level", Json::uint(s.step_level as usize)),
        ("sensitivity", Json::Num(s.sensitivity)),
        ("payload_len", Json::uint(s.payload_len)),
        ("header_edges", Json::uint(s.header_edges)),
        ("payload_edges", Json::uint(s.payload_edges)),
        ("symmetric_edges", Json::uint(s.symmetric_edges)),
        ("twin_edges_separated", Json::uint(s.twin_edges_separated)),
        ("twin_edges_left", Json::uint(s.twin_edges_left)),
        (
            "steps",
            Json::obj(vec![
                ("theta_deg", Json::Num(s.steps.theta_deg)),
                ("r", Json::Num(s.steps.r)),
                ("phi_deg", Json::Num(s.steps.phi_deg)),
            ]),
        ),
    ])
}

/// The JSON name of a region's reason.
pub fn damage_name(d: DamageReason) -> &'static str {
    match d {
        DamageReason::FacesMissing => "faces_missing",
        DamageReason::IrregularPatch => "irregular_patch",
        DamageReason::ConnectivityChanged => "connectivity_changed",
        DamageReason::DegenerateEdge => "degenerate_edge",
    }
}

/// The JSON name of a settings mismatch.
pub fn mismatch_name(m: meshseal::SettingsMismatch) -> &'static str {
    use meshseal::SettingsMismatch as S;
    match m {
        S::SealedKeyed => "sealed_keyed",
        S::SealedPaper(Primitives::Two) => "sealed_paper_2",
        S::SealedPaper(Primitives::Three) => "sealed_paper_3",
        S::SealedKeyedDefaults => "sealed_keyed_defaults",
        S::SealedThreePrimitives => "sealed_3_primitives",
        S::SealedTwoPrimitives => "sealed_2_primitives",
    }
}

/// A region's reason in words.
pub fn damage_text(d: DamageReason) -> &'static str {
    match d {
        DamageReason::FacesMissing => "faces missing",
        DamageReason::IrregularPatch => "irregular patch: remeshed or stitched in",
        DamageReason::ConnectivityChanged => "connectivity changed",
        DamageReason::DegenerateEdge => "degenerate coarse edge",
    }
}

pub fn report_json(r: &Report, file: &str) -> Json {
    let regions = r
        .regions
        .iter()
        .map(|g| {
            Json::obj(vec![
                ("vertex_count", Json::uint(g.vertices.len())),
                ("bbox_min", Json::nums(&g.bbox_min)),
                ("bbox_max", Json::nums(&g.bbox_max)),
                ("undecidable", Json::Bool(g.undecidable)),
                (
                    "reason",
                    g.damage.map_or(Json::Null, |d| Json::str(damage_name(d))),
                ),
            ])
        })
        .collect();
    let undecidable_vertices = r
        .undecidable_vertices()
        .into_iter()
        .map(|v| Json::Int(v as i64))
        .collect();
    let structure = r
        .structure_changes
        .iter()
        .map(|c| {
            Json::str(match c {
                meshseal::StructureChange::ComponentsRemoved => "components_removed",
                meshseal::StructureChange::ComponentsAdded => "components_added",
                meshseal::StructureChange::ComponentsDuplicated => "components_duplicated",
                meshseal::StructureChange::EdgesChanged => "edges_changed",
                meshseal::StructureChange::ComponentsReplaced => "components_replaced",
            })
        })
        .collect();
    Json::obj(vec![
        ("file", Json::str(file)),
        ("authentic", Json::Bool(r.authentic)),
        ("verdict", Json::str(verdict_name(r.verdict))),
        ("reason", r.reason.as_deref().map_or(Json::Null, Json::str)),
        ("likely_wrong_key", Json::Bool(r.likely_wrong_key)),
        (
            "settings_mismatch",
            r.settings_mismatch
                .map_or(Json::Null, |m| Json::str(mismatch_name(m))),
        ),
        (
            "identity",
            r.identity
                .map_or(Json::Null, |i| Json::str(format!("{i:016x}"))),
        ),
        (
            "sealed_precision",
            r.sealed
                .map_or(Json::Null, |s| Json::str(precision_name(s.precision))),
        ),
        (
            "payload_hex",
            r.payload
                .as_deref()
                .map_or(Json::Null, |p| Json::str(hex(p))),
        ),
        ("payload_damaged", Json::Bool(r.payload_damaged)),
        ("structure_changes", Json::Arr(structure)),
        (
            "provenance",
            Json::Arr(
                r.provenance
                    .iter()
                    .map(|p| {
                        Json::obj(vec![
                            ("identity", Json::str(format!("{:016x}", p.identity))),
                            ("edges", Json::uint(p.edges)),
                        ])
                    })
                    .collect(),
            ),
        ),
        ("undecidable_edge_count", Json::uint(r.undecidable_edges)),
        ("symmetric_edge_count", Json::uint(r.symmetric_edges)),
        ("undecidable_vertices", Json::Arr(undecidable_vertices)),
        ("vertex_count", Json::uint(r.vertex_count())),
        ("invalid_vertex_count", Json::uint(r.invalid_vertex_count())),
        ("coarse_edge_count", Json::uint(r.coarse_edge_count())),
        ("invalid_edge_count", Json::uint(r.invalid_edge_count())),
        (
            "edges_needing_tolerance",
            Json::uint(r.edges_needing_tolerance),
        ),
        ("primitives", Json::Int(primitives_count(r.primitives))),
        ("precision", Json::str(precision_name(r.precision))),
        (
            "invalid_vertices",
            Json::Arr(
                r.invalid_vertices()
                    .into_iter()
                    .map(|v| Json::Int(v as i64))
                    .collect(),
            ),
        ),
        ("regions", Json::Arr(regions)),
    ])
}

/// Vertex colours of the tamper map (the paper's Figure 4).
pub fn map_colors(r: &Report) -> Vec<[u8; 3]> {
    r.vertex_state
        .iter()
        .map(|s| match s {
            EdgeState::Valid => VALID_COLOR,
            EdgeState::Invalid => INVALID_COLOR,
            EdgeState::Undecidable => UNDECIDABLE_COLOR,
        })
        .collect()
}

/// Write the map mesh and/or its picture.
pub fn write_map(
    mesh: &Mesh,
    r: &Report,
    map: Option<&Path>,
    png: Option<&Path>,
    size: u32,
    w: WriteOptions,
) -> Res<()> {
    let colors = map_colors(r);
    if let Some(path) = map {
        let out = MeshOut {
            positions: mesh.positions(),
            triangles: mesh.triangles(),
            stored: stored_of(mesh.precision()),
            colors: Some(&colors),
        };
        io::write_mesh(path, &out, w)?;
    }
    if let Some(path) = png {
        let img = render::render_views(mesh.positions(), mesh.triangles(), &colors, size);
        render::write_png(path, &img)?;
    }
    Ok(())
}

pub fn verify(a: &VerifyArgs) -> Res<u8> {
    for p in a.map.iter() {
        check_output(p)?;
    }
    let keys = load_key(&a.key)?;
    let name = a.input.display().to_string();
    let mesh = load_mesh(&a.input)?;
    let mut bar = crate::progress::Bar::stderr("verifying");
    let r = meshseal::verify_with_progress(&mesh, &keys, &a.params, &mut |f| bar.update(f));
    bar.finish();
    let r = r.map_err(|e| format!("{name}: {e}"))?;
    if let Some(path) = &a.report {
        std::fs::write(path, report_json(&r, &name).pretty())
            .map_err(|e| format!("{}: cannot write: {e}", path.display()))?;
    }
    write_map(
        &mesh,
        &r,
        a.map.as_deref(),
        a.png.as_deref(),
        a.png_size,
        a.write,
    )?;
    if a.json {
        out!("{}", report_json(&r, &name).pretty());
    } else {
        print_report(&r, &name)?;
    }
    Ok(verdict_status(r.verdict))
}

pub fn print_report(r: &Report, name: &str) -> Res<()> {
    let n = r.vertex_count().max(1) as f64;
    outln!("{name}: {}", verdict_name(r.verdict).to_uppercase());
    if let Some(why) = &r.reason {
        outln!("  {why}");
    }
    if let Some(id) = r.identity {
        outln!("  seal identity {id:016x}");
    }
    for p in r.provenance.iter().skip(1) {
        outln!(
            "  another seal  {:016x} (same key) holds {} coarse edges",
            p.identity,
            p.edges
        );
    }
    if let Some(p) = &r.payload {
        outln!("  payload       {} bytes: {}", p.len(), hex(p));
    }
    if r.undecidable_edges > 0 {
        outln!("  undecidable coarse edges {}", r.undecidable_edges);
    }
    outln!(
        "  vertices      {}, invalid {} ({:.2}%)",
        r.vertex_count(),
        r.invalid_vertex_count(),
        100.0 * r.invalid_vertex_count() as f64 / n
    );
    outln!(
        "  coarse edges  {}, invalid {}, stored as {}",
        r.coarse_edge_count(),
        r.invalid_edge_count(),
        precision_name(r.precision)
    );
    if !r.regions.is_empty() {
        outln!("  {} region(s) not valid:", r.regions.len());
        const SHOWN: usize = 10;
        for (i, g) in r.regions.iter().take(SHOWN).enumerate() {
            outln!(
                "    {:>3}: {} vertices{}{}, bbox [{:.4}, {:.4}, {:.4}] .. [{:.4}, {:.4}, {:.4}]",
                i + 1,
                g.vertices.len(),
                if g.undecidable { " (undecidable)" } else { "" },
                g.damage
                    .map_or(String::new(), |d| format!(" ({})", damage_text(d))),
                g.bbox_min[0],
                g.bbox_min[1],
                g.bbox_min[2],
                g.bbox_max[0],
                g.bbox_max[1],
                g.bbox_max[2]
            );
        }
        if r.regions.len() > SHOWN {
            outln!(
                "    ... and {} more (see --report)",
                r.regions.len() - SHOWN
            );
        }
    }
    Ok(())
}

pub fn info(input: &Path, json: bool) -> Res<u8> {
    let name = input.display().to_string();
    let mesh = load_mesh(input)?;
    let precision = &precision_name(mesh.precision())[..];
    let info = match meshseal::info(&mesh) {
        Ok(i) => i,
        Err(e) => {
            // Not a manifold (or not orientable): no shape counts to give.
            if json {
                out!(
                    "{}",
                    Json::obj(vec![
                        ("file", Json::str(&name)),
                        ("vertices", Json::uint(mesh.vertex_count())),
                        ("faces", Json::uint(mesh.face_count())),
                        ("precision", Json::str(precision)),
                        ("semi_regular", Json::Bool(false)),
                        ("reason", Json::str(e.to_string())),
                    ])
                    .pretty()
                );
            } else {
                outln!(
                    "{name}: {} vertices, {} faces ({precision})",
                    mesh.vertex_count(),
                    mesh.face_count()
                );
                outln!("  semi-regular: no: {e}");
            }
            return Ok(1);
        }
    };
    let s = &info.shape;
    if json {
        let mut f = vec![
            ("file", Json::str(&name)),
            ("vertices", Json::uint(info.vertices)),
            ("faces", Json::uint(info.faces)),
            ("precision", Json::str(precision)),
            ("components", Json::uint(s.components)),
            ("boundary_loops", Json::uint(s.boundary_loops)),
            ("boundary_edges", Json::uint(s.boundary_edges)),
            ("genus", Json::uint(s.genus)),
            ("euler_characteristic", Json::Int(s.euler_characteristic)),
            ("semi_regular", Json::Bool(info.decomposition.is_ok())),
        ];
        match &info.decomposition {
            Ok(d) => f.extend([
                ("even_vertices", Json::uint(d.even_vertices)),
                ("odd_vertices", Json::uint(d.odd_vertices)),
                ("coarse_edges", Json::uint(d.coarse_edges)),
                ("coarse_faces", Json::uint(d.coarse_faces)),
                ("boundary_coarse_edges", Json::uint(d.boundary_coarse_edges)),
                ("tie_broken_components", Json::uint(d.tie_broken_components)),
            ]),
            Err(e) => f.push(("reason", Json::str(e.to_string()))),
        }
        out!("{}", Json::obj(f).pretty());
    } else {
        outln!(
            "{name}: {} vertices, {} faces ({precision})",
            info.vertices,
            info.faces
        );
        outln!(
            "  components {}, boundary loops {} ({} boundary edges), genus {}, Euler characteristic {}",
            s.components, s.boundary_loops, s.boundary_edges, s.genus, s.euler_characteristic
        );
        match &info.decomposition {
            Ok(d) => {
                outln!("  semi-regular: yes");
                outln!(
                    "  coarse mesh: {} vertices (even), {} faces; {} coarse edges = odd vertices ({} on a boundary)",
                    d.even_vertices, d.coarse_faces, d.coarse_edges, d.boundary_coarse_edges
                );
                if d.tie_broken_components > 0 {
                    outln!(
                        "  {} component(s) admit several decompositions; the tie rule chose one (the key decides at verification)",
                        d.tie_broken_components
                    );
                }
            }
            Err(e) => outln!("  semi-regular: no: {e}"),
        }
    }
    Ok(if info.decomposition.is_ok() { 0 } else { 1 })
}
