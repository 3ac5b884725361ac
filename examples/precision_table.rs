//! Issue 8's table: false alarms, detection, distortion and edges needing the
//! tolerance, for the calibrated defaults and the paper preset, on every shared
//! mesh and two generated ones. Prints markdown.
//!
//! `cargo run --release --example precision_table -- [TRIALS]` (default 20)

#[path = "../tests/common/mod.rs"]
mod common;
use common::*;
use meshseal::{seal, shapes, verify, KeySet, Mesh, Params, Precision, Primitives};

fn main() {
    let trials: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let key = KeySet::from_secret(*b"precision table key, 32 bytes!!!");
    let mut meshes: Vec<(String, Mesh)> = vec![
        (
            "icosphere L5 (generated)".into(),
            shapes::icosphere(5, 0.05, 1),
        ),
        (
            "regular torus (generated)".into(),
            shapes::torus(24, 12, 2, 0.05, 3, false),
        ),
    ];
    meshes.extend(shared_meshes());
    let mut two = Params::calibrated();
    two.primitives = Primitives::Two;
    let mut paper_f32 = Params::paper();
    paper_f32.target_precision = Precision::F32;
    let presets = [
        ("calibrated (3 primitives)", Params::calibrated()),
        ("calibrated, 2 primitives", two),
        ("paper", Params::paper()),
        ("paper, sealed at f32", paper_f32),
    ];
    println!("{trials} random similarities per mesh (rotation, scale log-uniform in [0.01, 100], translation up to 10 diagonals, vertex and face shuffle), stored in float32. Detection: uniform noise of 1e-5 and 1e-4 of the diagonal on a 1% patch, 3 patches, f32.\n");
    println!("| preset | mesh | copies with false alarms | flagged vertices (all copies) | edges needing tolerance (per copy) | detection 1e-5 | detection 1e-4 | RMS | max | mean |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (pname, p) in &presets {
        for (name, mesh) in &meshes {
            let mut sealed = mesh.clone();
            let st = match seal(&mut sealed, &key, p) {
                Ok(s) => s,
                Err(e) => {
                    println!("| {pname} | {name} | seal failed: {e} | | | | | | | |");
                    continue;
                }
            };
            let (mut bad_copies, mut flagged, mut needing) = (0, 0, 0);
            for t in 0..trials {
                let moved = random_similarity(
                    &shuffle(&sealed, t).0,
                    1000 + t,
                    0.01,
                    100.0,
                    10.0,
                    Precision::F32,
                );
                let r = verify(&moved, &key, p).unwrap();
                bad_copies += !r.authentic as usize;
                flagged += r.invalid_vertex_count();
                needing += r.edges_needing_tolerance;
            }
            let diag = sealed.diagonal();
            let mut det = [0.0; 2];
            for (i, amp) in [1e-5, 1e-4].into_iter().enumerate() {
                for s in 0..3 {
                    let pv = patch(&sealed, 0.01, 77 + s);
                    let a = noise(&sealed, &pv, amp * diag, s, Precision::F32);
                    det[i] += flagged_share(&verify(&a, &key, p).unwrap(), &pv) / 3.0;
                }
            }
            println!(
                "| {pname} | {name} | {bad_copies} / {trials} | {flagged} | {:.1} | {:.1}% | {:.1}% | {:.2e} | {:.2e} | {:.2e} |",
                needing as f64 / trials as f64,
                100.0 * det[0],
                100.0 * det[1],
                st.rms_displacement,
                st.max_displacement,
                st.mean_displacement
            );
        }
    }
}
