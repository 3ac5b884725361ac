//! The CLI half of the bad-input catalogue (issue 7): every error a mesh file or
//! an option can cause gives exit status 2 and one line naming the file and the
//! problem; nothing is written. The C ABI half is in c_tests/test_c_api.c, the
//! Rust API half in tests/bad_input.rs.

mod common;

use common::*;

const TET_V: &str = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n";

#[test]
fn each_mesh_error_exits_2_naming_file_and_problem() {
    let d = scratch("bad-input");
    let key = key_file(&d);
    // A valid semi-regular mesh with one coarse edge collapsed.
    let ico = meshseal::shapes::icosphere(2, 0.05, 1);
    let e = meshseal::decompose(&ico).unwrap().edges[0];
    let mut pos = ico.positions().to_vec();
    pos[e.b as usize] = pos[e.a as usize];
    let collapsed =
        meshseal::Mesh::new(pos, ico.triangles().to_vec(), meshseal::Precision::F64).unwrap();
    let collapsed_path = d.join("collapsed.off");
    write_off(&collapsed_path, &collapsed);

    let cases: Vec<(&str, String, &str)> = vec![
        ("empty.off", "OFF\n0 0 0\n".into(), "empty mesh"),
        (
            "range.off",
            format!("OFF\n4 4 0\n{TET_V}3 0 2 1\n3 0 1 3\n3 1 2 9\n3 2 0 3\n"),
            "refers to vertex 9",
        ),
        (
            "degenerate.off",
            format!("OFF\n4 4 0\n{TET_V}3 0 2 1\n3 0 0 3\n3 1 2 3\n3 2 0 3\n"),
            "repeats a vertex",
        ),
        (
            "nan.off",
            "OFF\n4 4 0\n0 0 0\n1 0 0\nnan 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 3\n".into(),
            "vertex 2",
        ),
        (
            "unreferenced.off",
            format!("OFF\n5 4 0\n{TET_V}5 5 5\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 3\n"),
            "used by no triangle",
        ),
        (
            "duplicate.off",
            "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 1 2 0\n".into(),
            "same three vertices",
        ),
        (
            "flipped.off",
            format!("OFF\n4 4 0\n{TET_V}3 0 2 1\n3 0 3 1\n3 1 2 3\n3 2 0 3\n"),
            "orientation",
        ),
        (
            "fin.off",
            "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n3 0 1 2\n3 1 0 3\n3 1 0 4\n".into(),
            "more than two triangles",
        ),
        (
            "bowtie.off",
            "OFF\n5 2 0\n0 0 0\n1 0 0\n0 1 0\n-1 0 0\n0 -1 0\n3 0 1 2\n3 0 3 4\n".into(),
            "non-manifold",
        ),
        (
            "tet.off",
            format!("OFF\n4 4 0\n{TET_V}3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 3\n"),
            "not a semi-regular mesh",
        ),
        (
            "huge.off",
            "OFF\n3 1 0\n0 0 0\n1e31 0 0\n0 1 0\n3 0 1 2\n".into(),
            "too large",
        ),
        (
            "parse.off",
            "OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n".into(),
            "parse.off:4",
        ),
    ];
    for (name, text, want) in &cases {
        let path = d.join(name);
        std::fs::write(&path, text).unwrap();
        let out = d.join(format!("{name}.sealed.off"));
        let line = fails(&["seal", "--key", s(&key), s(&path), s(&out)], want);
        assert!(
            line.contains(name),
            "{name}: the message names the file: {line}"
        );
        assert!(
            !out.exists(),
            "{name}: a failed seal wrote {}",
            out.display()
        );
        if *name == "tet.off" {
            // A manifold mesh that is not semi-regular gets a report: tampered,
            // the broken connectivity located (exit 1).
            let r = run(&["verify", "--key", s(&key), s(&path)]);
            assert_eq!(r.code, 1, "{}{}", r.stdout, r.stderr);
            assert!(
                r.stdout.contains("subdivision connectivity is broken"),
                "{}",
                r.stdout
            );
        } else {
            fails(&["verify", "--key", s(&key), s(&path)], want);
        }
    }
    let line = fails(
        &[
            "seal",
            "--key",
            s(&key),
            s(&collapsed_path),
            s(&d.join("c.off")),
        ],
        "zero length",
    );
    assert!(line.contains("collapsed.off"));
    // A parameter out of range.
    let good = d.join("good.off");
    write_off(&good, &ico);
    fails(
        &[
            "seal",
            "--key",
            s(&key),
            "--symbols",
            "1",
            s(&good),
            s(&d.join("p.off")),
        ],
        "symbols",
    );
    // Storing at float32 would itself move the mesh: refused, not sealed.
    let far: Vec<[f64; 3]> = ico
        .positions()
        .iter()
        .map(|p| [p[0] + 1e9, p[1], p[2]])
        .collect();
    let far = meshseal::Mesh::new(far, ico.triangles().to_vec(), meshseal::Precision::F64).unwrap();
    let far_path = d.join("far.off");
    write_off(&far_path, &far);
    fails(
        &["seal", "--key", s(&key), s(&far_path), s(&d.join("f.off"))],
        "too large",
    );
}
