//! How far chained code books would separate twins, and what they would cost
//! in readings (SECURITY.md, "What is still open": copies between same-shape
//! edges on dense meshes). A measurement, not a test: nothing here is used
//! by the library.
//!
//! ```sh
//! cargo run --release --example chain_study          # about a minute
//! ```
//!
//! Each mesh is sealed (default parameters, a fixed key and identity), then
//! for every coarse edge of the sealed mesh:
//!
//! * its exact descriptor key at the seal's level, as the seal reads it;
//! * its twins: the edges with the same exact key (a copy between two of
//!   them is valid today);
//! * a chain word: the sorted grid indices of the coefficients of its four
//!   neighbours (the other edges of its two coarse triangles) on a grid
//!   named per row; twins whose chain words differ would read different code
//!   books under a chained code book;
//! * ambiguity: whether a neighbour's tolerance box, for a copy stored as
//!   float32 and moved 1.9 diagonals (within the default budget), straddles
//!   a line of that grid (the grid is not one the seal keeps coefficients
//!   off), and whether a neighbour is read at several scale steps or frames
//!   there (then its grid index depends on which reading is right).
//!
//! Grids: "own block" is each neighbour's own code-book block (16 x 8 x 8 of
//! its cells, at its own scale step, in its frame, on its keyed dither: a box
//! that fits its cell fits its block, so a genuine copy straddles none at its
//! exact reading, only where it is read at another step or frame); the
//! others are frame-free: the distance along the edge line and from it, in
//! the neighbour's own cells or (step-free) in cells of the seal's level
//! regardless of the neighbour's scale step, grids the seal does not keep
//! coefficients off.

use meshseal::codebook::{cell_size, edge_scale, scale_steps, step_window, EdgeBook, KeyedBook};
use meshseal::frame::{component_scales, edge_frames, orientations, EdgeFrame};
use meshseal::*;
use std::collections::HashMap;
use std::path::PathBuf;

/// One edge as the seal placed it.
struct Edge {
    desc: Option<u64>,
    /// Its code book at its exact scale step (with the keyed dither).
    book: Option<EdgeBook>,
    u: [f64; 3],
    /// Half-widths of its box at the budget.
    err: [f64; 3],
    flat: bool,
    /// Read at several scale steps at the budget.
    steps: bool,
    /// Read in several frames at the budget.
    frames: bool,
    /// Either.
    several: bool,
}

/// A grid the neighbours' coefficients are read on.
#[derive(Clone, Copy)]
enum Grid {
    /// The neighbour's own code-book block (16 x 8 x 8 of its cells, 32 x 32
    /// on a flat frame), in its frame, on its keyed dither.
    Block,
    /// Along and from the edge line, a side in cells of the seal's level.
    StepFree(f64),
    /// Along and from the edge line, a side in the neighbour's own cells
    /// (its scale step; no frame).
    FrameFree(f64),
}

fn edges_of(mesh: &Mesh, keys: &KeySet, params: &Params, level: u32) -> (Decomposition, Vec<Edge>) {
    let pos = mesh.positions();
    let dec = decompose(mesh).expect("a sealed mesh decomposes");
    let book = KeyedBook::new(keys, params);
    let (tri_comp, signs) = orientations(pos, &dec, &|_| 0.0);
    let meshseal::frame::ComponentScales { lambda, window, .. } =
        component_scales(pos, &dec, &tri_comp, signs.len());
    let far = 1.9 * mesh.diagonal();
    let err = Precision::F32.error_model(params.tolerance_factor);
    let norm = |p: [f64; 3]| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    let budget = |v: u32| err.at(norm(pos[v as usize]) + far);
    let edges = dec
        .edges
        .iter()
        .map(|e| {
            let c = tri_comp[e.tris[0] as usize] as usize;
            let sigma = if signs[c] < 0 { -1.0 } else { 1.0 };
            let mut frames: Vec<EdgeFrame> = Vec::new();
            edge_frames(pos, e, sigma, &|_| 0.0, &mut frames);
            let f = *frames
                .iter()
                .find(|f| f.primary && !f.flat)
                .or(frames.iter().find(|f| f.primary))
                .expect("every edge has a frame");
            let scale = lambda[c] / f.l;
            let n = f.feature_count;
            let desc = book.exact_desc_key(
                &f.features[..n],
                &f.feature_cond[..n],
                scale,
                level,
                params.descriptor_cells,
            );
            let kappa = f.kappa_at(f.u);
            let q = edge_scale(kappa, f.kappa_growth(), scale, level);
            let steps = scale_steps(
                q,
                step_window(window[c], kappa, f.kappa_growth(), scale, level),
            );
            let mut at_budget: Vec<EdgeFrame> = Vec::new();
            edge_frames(pos, e, sigma, &budget, &mut at_budget);
            let err = at_budget
                .iter()
                .filter(|b| b.flat == f.flat && b.axes[0].dot(f.axes[0]) > 0.5)
                .fold([0.0f64; 3], |a, b| [0, 1, 2].map(|k| a[k].max(b.err[k])));
            let j0 = *scale_steps(q, 0.0).start();
            Edge {
                desc,
                book: desc.map(|k| book.edge_book(k, level + j0, f.flat)),
                u: f.u,
                err,
                flat: f.flat,
                steps: steps.clone().count() > 1,
                frames: at_budget.len() > 1,
                several: steps.count() > 1 || at_budget.len() > 1,
            }
        })
        .collect();
    (dec, edges)
}

fn index(e: &Edge, x: [f64; 3], grid: Grid, base: f64) -> [i64; 3] {
    match grid {
        Grid::Block => {
            let shift = if e.flat { [5, 5, 63] } else { [4, 3, 3] };
            match &e.book {
                Some(b) => [0, 1, 2].map(|k| b.index(x[k], k) >> shift[k]),
                None => [i64::MIN; 3],
            }
        }
        Grid::StepFree(side) | Grid::FrameFree(side) => {
            let d = if e.flat {
                x[1].abs()
            } else {
                (x[1] * x[1] + x[2] * x[2]).sqrt()
            };
            let g = match grid {
                Grid::StepFree(_) => side * base,
                _ => side * e.book.map_or(f64::NAN, |b| b.cell),
            };
            [(x[0].abs() / g).floor() as i64, (d / g).floor() as i64, 0]
        }
    }
}

/// Whether the box at the budget meets more than one grid cell.
fn straddles(e: &Edge, grid: Grid, base: f64) -> bool {
    let home = index(e, e.u, grid, base);
    (0..8).any(|m: usize| {
        let x = [0, 1, 2].map(|k| e.u[k] + if m >> k & 1 == 0 { -e.err[k] } else { e.err[k] });
        index(e, x, grid, base) != home
    })
}

fn study(name: &str, mut mesh: Mesh) {
    let keys = KeySet::from_secret([0x5e; 32]);
    let params = Params::default();
    let options = SealOptions {
        payload: vec![],
        identity: Some(0xadc0_ffee),
    };
    let stats = seal_with(&mut mesh, &keys, &params, &options).expect("the mesh seals");
    let level = stats.step_level;
    let (dec, edges) = edges_of(&mesh, &keys, &params, level);
    let n = edges.len();
    let mut tri_edges: Vec<Vec<u32>> = vec![Vec::new(); dec.coarse_triangles.len()];
    for (i, e) in dec.edges.iter().enumerate() {
        for &t in &e.tris {
            if let Some(list) = tri_edges.get_mut(t as usize) {
                list.push(i as u32);
            }
        }
    }
    let neighbours: Vec<Vec<u32>> = (0..n)
        .map(|i| {
            let mut v: Vec<u32> = dec.edges[i]
                .tris
                .iter()
                .filter_map(|&t| tri_edges.get(t as usize))
                .flatten()
                .copied()
                .filter(|&j| j as usize != i)
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        })
        .collect();
    let pct = |k: usize| 100.0 * k as f64 / n.max(1) as f64;
    let mut per_key: HashMap<u64, usize> = HashMap::new();
    for k in edges.iter().filter_map(|e| e.desc) {
        *per_key.entry(k).or_default() += 1;
    }
    let twins: usize = per_key.values().filter(|&&c| c > 1).sum();
    let several = edges.iter().filter(|e| e.several).count();
    let (by_steps, by_frames) = (
        edges.iter().filter(|e| e.steps).count(),
        edges.iter().filter(|e| e.frames).count(),
    );
    let beside_several = (0..n)
        .filter(|&i| neighbours[i].iter().any(|&j| edges[j as usize].several))
        .count();
    println!(
        "{name}: level {level}, {n} coarse edges, {twins} with an exact-key twin ({:.2}%); \
         read at several scale steps or frames at the budget {several} ({:.2}%: steps \
         {by_steps}, frames {by_frames}), with such a neighbour {beside_several} ({:.2}%)",
        pct(twins),
        pct(several),
        pct(beside_several)
    );
    let base = cell_size(level);
    let grids = [
        ("own block (16 x 8 x 8 own cells)", Grid::Block),
        ("frame-free, 16 own cells", Grid::FrameFree(16.0)),
        ("step-free, 16 cells of the level", Grid::StepFree(16.0)),
        ("step-free, 64 cells of the level", Grid::StepFree(64.0)),
    ];
    for (label, grid) in grids {
        let mut per_chain: HashMap<(u64, Vec<[i64; 3]>), usize> = HashMap::new();
        for (i, e) in edges.iter().enumerate() {
            if let Some(k) = e.desc {
                let mut word: Vec<[i64; 3]> = neighbours[i]
                    .iter()
                    .map(|&j| {
                        let nb = &edges[j as usize];
                        index(nb, nb.u, grid, base)
                    })
                    .collect();
                word.sort_unstable();
                *per_chain.entry((k, word)).or_default() += 1;
            }
        }
        let left: usize = per_chain.values().filter(|&&c| c > 1).sum();
        let straddling: Vec<bool> = edges.iter().map(|e| straddles(e, grid, base)).collect();
        let beside = (0..n)
            .filter(|&i| neighbours[i].iter().any(|&j| straddling[j as usize]))
            .count();
        println!(
            "  {label:<34} twins left with the chain {left} ({:.2}% of the twins); boxes \
             straddling a grid line {} ({:.2}%), edges with such a neighbour {beside} ({:.2}%)",
            100.0 * left as f64 / twins.max(1) as f64,
            straddling.iter().filter(|&&s| s).count(),
            pct(straddling.iter().filter(|&&s| s).count()),
            pct(beside)
        );
    }
}

fn read_off(path: &PathBuf) -> Option<Mesh> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut tok = text.split_whitespace();
    (tok.next()? == "OFF").then_some(())?;
    let mut num = || tok.next().and_then(|t| t.parse::<f64>().ok());
    let (nv, nf) = (num()? as usize, num()? as usize);
    num()?;
    let mut pos = Vec::with_capacity(nv);
    for _ in 0..nv {
        pos.push([num()?, num()?, num()?]);
    }
    let mut tris = Vec::with_capacity(nf);
    for _ in 0..nf {
        (num()? == 3.0).then_some(())?;
        tris.push([num()? as u32, num()? as u32, num()? as u32]);
    }
    Mesh::new(pos, tris, Precision::F64).ok()
}

fn main() {
    let dir = std::env::var("MESHSEAL_SHARED_MESHES").map_or_else(
        |_| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes"),
        PathBuf::from,
    );
    match read_off(&dir.join("fandisk_remesh_51k.off")) {
        Some(m) => study("fandisk_remesh_51k", m),
        None => println!("fandisk_remesh_51k: skipped (no {})", dir.display()),
    }
    study("icosphere 41K (bumps 0.02)", shapes::icosphere(6, 0.02, 5));
    study("icosphere 655K (bumps 0.02)", shapes::icosphere(8, 0.02, 5));
}
