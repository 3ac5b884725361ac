//! End-to-end tests of the `meshseal` binary: keygen, seal, verify (exit
//! codes, JSON report, map colours, PNG), info and demo.

mod common;

use common::*;
use std::path::Path;

/// Move vertices `which` of an OFF file written by the tool by `dx` in x.
fn tamper_off(src: &Path, dst: &Path, which: &[usize], dx: f32) {
    let text = std::fs::read_to_string(src).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    assert!(lines[0] == "OFF");
    for &v in which {
        let line = &mut lines[2 + v];
        // Kept at f32, the precision the file was sealed at.
        let mut t: Vec<f32> = line
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        t[0] += dx;
        *line = format!("{} {} {}", t[0], t[1], t[2]);
    }
    std::fs::write(dst, lines.join("\n") + "\n").unwrap();
}

#[test]
fn keygen_writes_a_private_key_and_never_overwrites_silently() {
    let d = scratch("keygen");
    let k = d.join("k.hex");
    let r = run(&["keygen", "--out", s(&k)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&k).unwrap();
    assert_eq!(text.len(), 65);
    assert!(text.ends_with('\n') && text[..64].bytes().all(|b| b.is_ascii_hexdigit()));
    assert!(
        !r.stdout.contains(&text[..64]) && !r.stderr.contains(&text[..64]),
        "the secret is never printed"
    );
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        assert_eq!(
            std::fs::metadata(&k).unwrap().permissions().mode() & 0o777,
            0o600
        );
    }
    fails(&["keygen", "--out", s(&k)], "already exists");
    assert_eq!(
        std::fs::read_to_string(&k).unwrap(),
        text,
        "the old key is kept"
    );
    assert_eq!(run(&["keygen", "--force", "--out", s(&k)]).code, 0);
    let again = std::fs::read_to_string(&k).unwrap();
    assert_ne!(again, text);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        assert_eq!(
            std::fs::metadata(&k).unwrap().permissions().mode() & 0o777,
            0o600
        );
    }
    assert_eq!(
        std::fs::read_dir(&d).unwrap().count(),
        1,
        "no temporary file left behind"
    );
    fails(&["keygen"], "--out");
}

#[test]
fn seal_verify_tamper_on_the_cut_icosahedron() {
    let Some(input) = shared_mesh("wtt_cut_ico_645.off") else {
        return;
    };
    let d = scratch("cut_ico");
    let key = key_file(&d);
    let sealed = d.join("sealed.off");

    let r = run(&["seal", "--key", s(&key), s(&input), s(&sealed)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout.contains("coarse edges sealed") && r.stdout.contains("max displacement"),
        "{}",
        r.stdout
    );

    let report = d.join("r.json");
    let r = run(&[
        "verify",
        "--key",
        s(&key),
        s(&sealed),
        "--report",
        s(&report),
    ]);
    assert_eq!(
        r.code, 0,
        "sealed mesh must verify: {}{}",
        r.stdout, r.stderr
    );
    assert!(r.stdout.contains("AUTHENTIC"));
    let j = json(&std::fs::read_to_string(&report).unwrap());
    assert!(j.get("authentic").bool());
    assert_eq!(j.get("vertex_count").num(), 645.0);
    assert_eq!(j.get("invalid_vertex_count").num(), 0.0);
    assert_eq!(j.get("invalid_edge_count").num(), 0.0);
    assert_eq!(j.get("coarse_edge_count").num(), 482.0);
    assert!(j.get("invalid_vertices").arr().is_empty() && j.get("regions").arr().is_empty());
    assert_eq!(j.get("precision").str(), "f32");
    assert!([2.0, 3.0].contains(&j.get("primitives").num()));

    // Move five vertices: tampered, and those five are among the invalid ones.
    let moved = [3usize, 100, 250, 400, 600];
    let bad = d.join("tampered.off");
    tamper_off(&sealed, &bad, &moved, 0.01);
    let (map, img) = (d.join("map.ply"), d.join("map.png"));
    let r = run(&[
        "verify",
        "--key",
        s(&key),
        s(&bad),
        "--json",
        "--map",
        s(&map),
        "--png",
        s(&img),
        "--png-size",
        "200",
    ]);
    assert_eq!(
        r.code, 1,
        "tampering must give exit 1: {}{}",
        r.stdout, r.stderr
    );
    let j = json(&r.stdout);
    assert!(!j.get("authentic").bool());
    let invalid: Vec<usize> = j
        .get("invalid_vertices")
        .arr()
        .iter()
        .map(|v| v.num() as usize)
        .collect();
    assert!(invalid.windows(2).all(|w| w[0] < w[1]), "sorted");
    assert_eq!(invalid.len() as f64, j.get("invalid_vertex_count").num());
    for v in moved {
        assert!(
            invalid.contains(&v),
            "moved vertex {v} must be flagged; flagged {invalid:?}"
        );
    }
    let regions = j.get("regions").arr();
    assert!(!regions.is_empty() && regions.len() <= invalid.len());
    let in_regions: f64 = regions.iter().map(|g| g.get("vertex_count").num()).sum();
    assert_eq!(in_regions, invalid.len() as f64);
    for g in regions {
        let (lo, hi) = (g.get("bbox_min").arr(), g.get("bbox_max").arr());
        assert!(lo.iter().zip(hi).all(|(a, b)| a.num() <= b.num()));
    }

    // Map: same vertices in the same order, white valid, red invalid.
    let m = read_map(&map);
    assert_eq!(m.positions.len(), 645);
    assert_eq!(m.faces, 1280);
    assert!(m.float_positions, "an f32 input gives an f32 map");
    for (i, c) in m.colors.iter().enumerate() {
        if invalid.contains(&i) {
            assert!(
                c[0] > 200 && c[1] < 80 && c[2] < 80,
                "vertex {i} should be red, is {c:?}"
            );
        } else {
            assert_eq!(*c, [255, 255, 255], "vertex {i} should be white");
        }
    }

    // PNG: four 200 px views, not blank, with red in it.
    let (w, h, rgb) = read_png(&img);
    assert_eq!((w, h), (800, 200));
    let px: Vec<[u8; 3]> = rgb.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let background = px[0];
    let covered = px.iter().filter(|p| **p != background).count();
    assert!(
        covered > px.len() / 10,
        "the mesh covers {covered} of {} pixels",
        px.len()
    );
    let distinct: std::collections::HashSet<_> = px.iter().collect();
    assert!(
        distinct.len() > 50,
        "shaded, not flat: {} colours",
        distinct.len()
    );
    assert!(
        px.iter().any(|p| p[0] > 150 && p[1] < 90 && p[2] < 90),
        "red invalid vertices are drawn"
    );
}

#[test]
fn wrong_key_is_not_authentic() {
    let Some(input) = shared_mesh("wtt_cut_ico_645.off") else {
        return;
    };
    let d = scratch("wrong_key");
    let key = key_file(&d);
    let sealed = d.join("s.ply");
    assert_eq!(
        run(&["seal", "--key", s(&key), s(&input), s(&sealed)]).code,
        0
    );
    let other = d.join("other.key");
    std::fs::write(&other, "ff".repeat(32)).unwrap();
    let r = run(&["verify", "--key", s(&other), s(&sealed)]);
    assert_eq!(r.code, 1, "{}", r.stdout);
}

#[test]
fn bunny_seal_json_and_verify() {
    let Some(input) = shared_mesh("wtt_bunny_16386.off") else {
        return;
    };
    let d = scratch("bunny");
    let key = key_file(&d);
    let out = d.join("bunny.ply");
    let r = run(&["seal", "--key", s(&key), "--json", s(&input), s(&out)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j = json(&r.stdout);
    assert_eq!(j.get("edges_sealed").num(), 12288.0);
    let (max, rms) = (
        j.get("max_displacement").num(),
        j.get("rms_displacement").num(),
    );
    assert!(
        rms > 0.0 && rms <= max && max < 0.01,
        "distortion {rms} {max}"
    );
    assert_eq!(j.get("precision").str(), "f32");
    assert!(j.get("steps").has("theta_deg") && j.get("steps").has("r"));
    let r = run(&["verify", "--key", s(&key), "--json", s(&out)]);
    assert_eq!(r.code, 0, "{}", r.stdout);
    assert_eq!(json(&r.stdout).get("vertex_count").num(), 16386.0);
}

#[test]
fn every_format_and_precision_round_trips_through_seal_and_verify() {
    let d = scratch("formats");
    let key = key_file(&d);
    let input = d.join("sphere.off");
    write_off(&input, &meshseal::shapes::icosphere(3, 0.05, 5));
    // The unsealed mesh does not verify: tampered (1), or indeterminate (3)
    // where its tolerance boxes cannot be read at any level it could carry.
    let unsealed = run(&["verify", "--key", s(&key), s(&input)]).code;
    assert!(unsealed == 1 || unsealed == 3, "exit {unsealed}");
    for precision in ["f32", "f64"] {
        for ext in ["off", "obj", "ply"] {
            let out = d.join(format!("sealed-{precision}.{ext}"));
            let r = run(&[
                "seal",
                "--key",
                s(&key),
                "--precision",
                precision,
                s(&input),
                s(&out),
            ]);
            assert_eq!(r.code, 0, "{}", r.stderr);
            let r = run(&["verify", "--key", s(&key), "--json", s(&out)]);
            assert_eq!(r.code, 0, "{ext} at {precision}: {}{}", r.stdout, r.stderr);
            assert_eq!(
                json(&r.stdout).get("precision").str(),
                precision,
                "{ext}: storage precision detected"
            );
        }
    }
    // An ascii PLY map, and the f64 input is read as f64.
    let map = d.join("map.ply");
    let r = run(&[
        "verify",
        "--key",
        s(&key),
        "--ply-ascii",
        "--map",
        s(&map),
        s(&d.join("sealed-f64.ply")),
    ]);
    assert_eq!(r.code, 0);
    let m = read_map(&map);
    assert!(!m.float_positions && m.colors.iter().all(|c| *c == [255, 255, 255]));
}

#[test]
fn parameters_must_match_and_are_checked() {
    let d = scratch("params");
    let key = key_file(&d);
    let input = d.join("patch.off");
    write_off(&input, &meshseal::shapes::patch(4, 3, 0.1, 3));
    let out = d.join("p.off");
    let r = run(&[
        "seal",
        "--key",
        s(&key),
        "--preset",
        "paper",
        "--primitives",
        "2",
        "--precision",
        "f64",
        s(&input),
        s(&out),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(
        run(&[
            "verify",
            "--key",
            s(&key),
            "--preset",
            "paper",
            "--primitives",
            "2",
            s(&out)
        ])
        .code,
        0
    );
    let r = run(&[
        "verify",
        "--key",
        s(&key),
        "--symbols",
        "16",
        "--preset",
        "paper",
        s(&out),
    ]);
    assert_eq!(r.code, 1, "other parameters do not verify");
    fails(
        &[
            "seal",
            "--key",
            s(&key),
            "--symbols",
            "1",
            s(&input),
            s(&out),
        ],
        "symbols",
    );
    fails(
        &[
            "seal",
            "--key",
            s(&key),
            "--primitives",
            "4",
            s(&input),
            s(&out),
        ],
        "--primitives",
    );
    fails(
        &[
            "seal",
            "--key",
            s(&key),
            "--step-r",
            "abc",
            s(&input),
            s(&out),
        ],
        "--step-r",
    );
    fails(
        &[
            "seal",
            "--key",
            s(&key),
            "--preset",
            "fast",
            s(&input),
            s(&out),
        ],
        "--preset",
    );
}

#[test]
fn usage_and_input_errors_exit_2_with_one_line() {
    let d = scratch("usage");
    let key = key_file(&d);
    let input = d.join("m.off");
    write_off(&input, &meshseal::shapes::icosphere(2, 0.05, 1));
    fails(&["frobnicate"], "unknown command");
    fails(&["seal", s(&input), "x.off"], "--key");
    fails(&["seal", "--key", s(&key), s(&input)], "IN and OUT");
    fails(
        &["verify", "--key", s(&key), "--bogus", s(&input)],
        "--bogus",
    );
    fails(
        &["seal", "--key", s(&key), s(&input), s(&d.join("x.stl"))],
        "x.stl",
    );
    fails(
        &["verify", "--key", s(&d.join("missing.key")), s(&input)],
        "missing.key",
    );
    fails(
        &["verify", "--key", s(&key), s(&d.join("missing.off"))],
        "missing.off",
    );
    let badkey = d.join("bad.key");
    std::fs::write(&badkey, "xyz\n").unwrap();
    fails(
        &["verify", "--key", s(&badkey), s(&input)],
        "bad.key: invalid key",
    );
    // Not semi-regular: a tetrahedron.
    let tet = d.join("tet.off");
    std::fs::write(
        &tet,
        "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 3\n",
    )
    .unwrap();
    fails(
        &["seal", "--key", s(&key), s(&tet), s(&d.join("o.off"))],
        "tet.off",
    );
    // Help is not an error.
    for args in [
        &["--help"][..],
        &["help", "verify"],
        &["seal", "--help"],
        &["--version"],
    ] {
        let r = run(args);
        assert_eq!(r.code, 0);
        assert!(!r.stdout.is_empty());
    }
}

#[test]
fn info_tells_whether_and_why() {
    let d = scratch("info");
    let ok = d.join("s.off");
    write_off(&ok, &meshseal::shapes::icosphere(2, 0.05, 1));
    let r = run(&["info", s(&ok)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout.contains("semi-regular: yes") && r.stdout.contains("162 vertices"),
        "{}",
        r.stdout
    );
    let r = run(&["info", "--json", s(&ok)]);
    let j = json(&r.stdout);
    assert!(j.get("semi_regular").bool());
    assert_eq!(j.get("coarse_edges").num(), 120.0);
    assert_eq!(j.get("genus").num(), 0.0);
    assert_eq!(j.get("components").num(), 1.0);
    assert_eq!(j.get("boundary_loops").num(), 0.0);

    let tet = d.join("tet.off");
    std::fs::write(
        &tet,
        "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 3\n",
    )
    .unwrap();
    let r = run(&["info", s(&tet)]);
    assert_eq!(r.code, 1);
    assert!(r.stdout.contains("semi-regular: no: "), "{}", r.stdout);
    let j = json(&run(&["info", "--json", s(&tet)]).stdout);
    assert!(!j.get("semi_regular").bool() && !j.get("reason").str().is_empty());

    if let Some(torus) = shared_mesh("wtt_torus_192.off") {
        let j = json(&run(&["info", "--json", s(&torus)]).stdout);
        assert_eq!(j.get("genus").num(), 1.0);
    }
}

#[test]
fn demo_runs_and_every_row_is_as_expected() {
    let d = scratch("demo");
    let r = run(&["demo", "--out", s(&d), "--level", "4"]);
    assert_eq!(r.code, 0, "{}{}", r.stdout, r.stderr);
    let rows: Vec<&str> = r
        .stdout
        .lines()
        .filter(|l| l.ends_with(" yes") || l.ends_with(" NO"))
        .collect();
    assert_eq!(rows.len(), 7, "{}", r.stdout);
    for stem in [
        "1-sealed",
        "2-similarity-shuffle",
        "3-noise",
        "4-deformation",
        "5-smoothing",
        "6-forgery",
        "7-unsealed-far",
    ] {
        for suffix in [".ply", "-map.ply", ".png", "-report.json"] {
            assert!(d.join(format!("{stem}{suffix}")).exists(), "{stem}{suffix}");
        }
    }
    // The files are usable with the ordinary commands.
    let key = d.join("demo.key");
    assert_eq!(
        run(&[
            "verify",
            "--key",
            s(&key),
            s(&d.join("2-similarity-shuffle.ply"))
        ])
        .code,
        0
    );
    assert_eq!(
        run(&["verify", "--key", s(&key), s(&d.join("3-noise.ply"))]).code,
        1
    );
}

/// Rewrite an OFF file with every coordinate rounded to `digits` significant
/// digits (what a C++ stream or OpenMesh's default `write_mesh` writes).
fn resave_off(src: &Path, dst: &Path, digits: u8) {
    let text = std::fs::read_to_string(src).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let nv: usize = lines[1].split_whitespace().next().unwrap().parse().unwrap();
    for line in &mut lines[2..2 + nv] {
        let t: Vec<String> = line
            .split_whitespace()
            .map(|x| meshseal::params::round_digits(x.parse().unwrap(), digits).to_string())
            .collect();
        *line = t.join(" ");
    }
    std::fs::write(dst, lines.join("\n") + "\n").unwrap();
}

#[test]
fn the_seal_says_what_it_achieved_and_a_six_digit_copy_gets_a_hint() {
    let d = scratch("six_digits");
    let key = key_file(&d);
    let input = d.join("sphere.off");
    write_off(&input, &meshseal::shapes::icosphere(4, 0.05, 1));
    let sealed = d.join("sealed.off");
    let r = run(&["seal", "--key", s(&key), "--json", s(&input), s(&sealed)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j = json(&r.stdout);
    assert_eq!(j.get("precision").str(), "f32");
    assert_eq!(j.get("translation_budget").num(), 2.0);
    let (cell, sens) = (j.get("cell_size").num(), j.get("sensitivity").num());
    assert!(
        cell > 0.0 && j.get("steps").get("r").num() == cell,
        "{}",
        r.stdout
    );
    assert!(sens > 0.0 && sens < 1e-2, "sensitivity {sens}");
    assert!(j.has("level"));
    // The twin edges: moved apart and left, never more than the edges sealed.
    let left = j.get("twin_edges_left").num();
    assert!(j.get("twin_edges_separated").num() >= 0.0);
    assert!(
        left >= 0.0 && left <= j.get("edges_sealed").num(),
        "{}",
        r.stdout
    );
    // The text form states the same.
    let r = run(&["seal", "--key", s(&key), s(&input), s(&d.join("again.off"))]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout
            .contains("sealed for f32, translation budget 2 diagonal(s)")
            && r.stdout.contains("sensitivity")
            && r.stdout.contains("cell "),
        "{}",
        r.stdout
    );
    // Saved with 6 digits: indeterminate (exit 3), with the hint.
    let six = d.join("six.off");
    resave_off(&sealed, &six, 6);
    let r = run(&["verify", "--key", s(&key), s(&six)]);
    eprintln!("{}", r.stdout);
    assert_eq!(r.code, 3, "{}", r.stdout);
    for want in [
        "looks rounded to 6 significant digits",
        "9 digits or binary",
        "seal for digits:6",
    ] {
        assert!(r.stdout.contains(want), "{want:?} missing: {}", r.stdout);
    }
    // Nine digits keep it.
    let nine = d.join("nine.off");
    resave_off(&sealed, &nine, 9);
    assert_eq!(run(&["verify", "--key", s(&key), s(&nine)]).code, 0);
    // Sealed for digits:6 (at the sealed placement: no translation budget),
    // a 6-digit copy is authentic.
    let text = d.join("text.off");
    let r = run(&[
        "seal",
        "--key",
        s(&key),
        "--precision",
        "digits:6",
        "--translation-budget",
        "0",
        "--json",
        s(&input),
        s(&text),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(json(&r.stdout).get("precision").str(), "digits:6");
    let resaved = d.join("text6.off");
    resave_off(&text, &resaved, 6);
    let r = run(&["verify", "--key", s(&key), "--json", s(&resaved)]);
    assert_eq!(r.code, 0, "{}", r.stdout);
    assert_eq!(json(&r.stdout).get("precision").str(), "digits:6");
}
