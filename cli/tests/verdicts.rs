//! Issue 13 through the tool: every mesh that parses gets a verdict (exit 0,
//! 1 or 3), broken connectivity is a tampered region with its reason, `--json`
//! always prints one JSON object (errors too), and a closed pipe or a full
//! disk ends with status 2, never a panic.

mod common;
use common::*;
use std::collections::HashMap;
use std::io::Read as _;
use std::path::Path;
use std::process::{Command, Stdio};

/// Flip one interior edge (both triangles' far vertices not yet adjacent).
fn flip_one_edge(m: &meshseal::Mesh) -> meshseal::Mesh {
    let tris = m.triangles();
    let mut face_of = HashMap::new();
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); m.vertex_count()];
    for (f, t) in tris.iter().enumerate() {
        for k in 0..3 {
            face_of.insert((t[k], t[(k + 1) % 3]), f);
            adj[t[k] as usize].push(t[(k + 1) % 3]);
        }
    }
    for (f, t) in tris.iter().enumerate() {
        let (u, v, w) = (t[0], t[1], t[2]);
        let Some(&g) = face_of.get(&(v, u)) else {
            continue;
        };
        let x = *tris[g].iter().find(|&&x| x != u && x != v).unwrap();
        if adj[w as usize].contains(&x) || adj[x as usize].contains(&w) {
            continue;
        }
        let mut out = tris.to_vec();
        out[f] = [w, u, x];
        out[g] = [x, v, w];
        return meshseal::Mesh::new(m.positions().to_vec(), out, m.precision()).unwrap();
    }
    panic!("no edge to flip");
}

fn sealed_sphere(d: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let key = key_file(d);
    let input = d.join("sphere.off");
    write_off(&input, &meshseal::shapes::icosphere(4, 0.05, 7));
    let sealed = d.join("sealed.off");
    let r = run(&["seal", "--key", s(&key), s(&input), s(&sealed)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    (key, sealed)
}

#[test]
fn broken_connectivity_is_a_tampered_region_with_a_reason() {
    let d = scratch("verdicts_connectivity");
    let (key, sealed) = sealed_sphere(&d);
    let m = meshseal_cli::commands::load_mesh(&sealed).unwrap();
    let flipped = d.join("flipped.off");
    write_off(&flipped, &flip_one_edge(&m));
    let mut fewer = m.triangles().to_vec();
    fewer.remove(100);
    let deleted = d.join("deleted.off");
    write_off(
        &deleted,
        &meshseal::Mesh::new(m.positions().to_vec(), fewer, m.precision()).unwrap(),
    );
    for (file, reason) in [
        (&flipped, "connectivity_changed"),
        (&deleted, "faces_missing"),
    ] {
        let r = run(&["verify", "--key", s(&key), "--json", s(file)]);
        assert_eq!(r.code, 1, "{}: {}{}", file.display(), r.stdout, r.stderr);
        let j = json(&r.stdout);
        assert_eq!(j.get("verdict").str(), "tampered");
        let regions = j.get("regions").arr();
        eprintln!(
            "{}: {} region(s), reasons {:?}, {} invalid vertices",
            file.display(),
            regions.len(),
            regions
                .iter()
                .map(|g| g.get("reason").clone())
                .collect::<Vec<_>>(),
            j.get("invalid_vertex_count").num()
        );
        assert!(
            regions
                .iter()
                .any(|g| *g.get("reason") == J::Str(reason.into())),
            "{}: no region with reason {reason}",
            file.display()
        );
        // The text report names the reason too.
        let t = run(&["verify", "--key", s(&key), s(file)]);
        assert_eq!(t.code, 1);
        assert!(
            t.stdout.contains("TAMPERED") && t.stdout.contains(&reason.replace('_', " ")),
            "{}",
            t.stdout
        );
    }
}

#[test]
fn json_errors_are_one_json_object_on_stdout() {
    let d = scratch("verdicts_json_errors");
    let (key, sealed) = sealed_sphere(&d);
    for (args, kind) in [
        (
            vec!["verify", "--key", s(&key), "--json", "missing.off"],
            "input",
        ),
        (
            vec!["verify", "--key", s(&key), "--json", "--bogus", s(&sealed)],
            "usage",
        ),
        (vec!["verify", "--json", s(&sealed)], "usage"),
        (vec!["info", "--json", "missing.ply"], "input"),
        (vec!["keygen", "--json"], "usage"),
    ] {
        let r = run(&args);
        assert_eq!(r.code, 2, "{args:?}");
        let j = json(&r.stdout);
        assert_eq!(j.get("error").get("kind").str(), kind, "{args:?}");
        assert!(!j.get("error").get("message").str().is_empty());
        assert_eq!(r.stderr.trim_end().lines().count(), 1, "{:?}", r.stderr);
    }
}

#[test]
fn no_arguments_is_a_usage_error_and_help_documents_the_exit_codes() {
    let r = run(&[]);
    assert_eq!(r.code, 2);
    assert!(r.stdout.is_empty());
    assert!(r.stderr.contains("usage:"), "{}", r.stderr);
    let h = run(&["help"]);
    assert_eq!(h.code, 0);
    for want in [
        "0 authentic",
        "1 tampered",
        "3 indeterminate",
        "2 bad input or usage",
    ] {
        assert!(h.stdout.contains(want), "help lacks {want:?}: {}", h.stdout);
    }
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    assert!(readme.contains("`--json` prints one JSON object"));
}

/// Spawn with stdout a pipe whose reader is closed at once.
fn closed_pipe(args: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_meshseal"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    (status.code(), err)
}

#[test]
fn a_closed_pipe_or_a_full_disk_is_status_2_never_a_panic() {
    let d = scratch("verdicts_pipes");
    let (key, sealed) = sealed_sphere(&d);
    let cases: Vec<Vec<&str>> = vec![
        vec!["help"],
        vec!["verify", "--key", s(&key), s(&sealed)],
        vec!["verify", "--key", s(&key), "--json", s(&sealed)],
        vec!["info", s(&sealed)],
    ];
    for args in &cases {
        let (code, err) = closed_pipe(args);
        eprintln!("{args:?} | (closed): status {code:?}, stderr {err:?}");
        assert!(code.is_some(), "{args:?}: killed by a signal");
        assert!(
            code == Some(2) || code == Some(0),
            "{args:?}: status {code:?}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: a closed pipe is quiet: {err}");
    }
    if !Path::new("/dev/full").exists() {
        eprintln!("skipping the full-disk case: no /dev/full");
        return;
    }
    for args in &cases {
        let out = Command::new(env!("CARGO_BIN_EXE_meshseal"))
            .args(args)
            .stdout(std::fs::File::create("/dev/full").unwrap())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            err.contains("cannot write to standard output"),
            "{args:?}: {err}"
        );
    }
}
