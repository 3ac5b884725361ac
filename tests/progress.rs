//! Progress reports and cancellation (issue 14): a cancelled seal leaves the
//! mesh bit-identical, a cancelled verify returns `Cancelled`, the callback is
//! called at most 100 times with non-decreasing fractions ending at 1.0 on
//! success, on one thread and on several.

use meshseal::{
    seal_with, seal_with_progress, shapes, verify, verify_with_progress, Error, ErrorCode, KeySet,
    Mesh, Params, SealOptions,
};

fn key() -> KeySet {
    KeySet::from_secret([42; 32])
}

fn options() -> SealOptions {
    SealOptions {
        payload: vec![],
        identity: Some(11),
    }
}

fn bits(m: &Mesh) -> Vec<u64> {
    m.positions()
        .iter()
        .flatten()
        .map(|x| x.to_bits())
        .collect()
}

type Callback<'a> = &'a mut dyn FnMut(f32) -> bool;

/// The fractions a successful call reports.
fn fractions(run: &mut dyn FnMut(Callback)) -> Vec<f32> {
    let mut seen = Vec::new();
    run(&mut |f| {
        seen.push(f);
        true
    });
    seen
}

fn check_fractions(what: &str, seen: &[f32]) {
    eprintln!("{what}: {} calls, first {:?}", seen.len(), seen.first());
    assert!(seen.len() <= 100, "{what}: {} calls", seen.len());
    assert!(seen.len() >= 10, "{what}: only {} calls", seen.len());
    assert!(
        seen.windows(2).all(|w| w[0] <= w[1]),
        "{what}: decreasing fractions {seen:?}"
    );
    assert!(seen.iter().all(|f| (0.0..=1.0).contains(f)), "{what}");
    assert_eq!(*seen.last().unwrap(), 1.0, "{what}: does not end at 1.0");
}

#[test]
fn reports_are_few_ordered_and_end_at_one() {
    // 30720 coarse edges: enough for the parallel path at 2 threads.
    let mesh = shapes::icosphere(6, 0.05, 50);
    for threads in [1, 2] {
        let mut params = Params::calibrated();
        params.threads = threads;
        let mut sealed = mesh.clone();
        let seen = fractions(&mut |cb| {
            sealed = mesh.clone();
            seal_with_progress(&mut sealed, &key(), &params, &options(), cb).unwrap();
        });
        check_fractions(&format!("seal, {threads} thread(s)"), &seen);
        // The same seal as without a callback.
        let mut plain = mesh.clone();
        seal_with(&mut plain, &key(), &params, &options()).unwrap();
        assert!(
            bits(&plain) == bits(&sealed),
            "the callback changed the seal"
        );

        let mut report = None;
        let seen = fractions(&mut |cb| {
            report = Some(verify_with_progress(&sealed, &key(), &params, cb).unwrap());
        });
        check_fractions(&format!("verify, {threads} thread(s)"), &seen);
        let report = report.unwrap();
        assert!(report.authentic);
        assert_eq!(report, verify(&sealed, &key(), &params).unwrap());
    }
}

#[test]
fn a_cancelled_seal_leaves_the_mesh_bit_identical() {
    let mesh = shapes::icosphere(4, 0.05, 9);
    let params = Params::calibrated();
    // How many reports a full seal makes, then cancel at several of them
    // (early in the decomposition, in the per-edge passes, at the last one
    // before 1.0).
    let mut copy = mesh.clone();
    let total = fractions(&mut |cb| {
        copy = mesh.clone();
        seal_with_progress(&mut copy, &key(), &params, &options(), cb).unwrap();
    })
    .len();
    assert!(total >= 10, "{total} reports");
    for stop_at in [1, 2, total / 2, total - 1] {
        let mut m = mesh.clone();
        let mut calls = 0;
        let r = seal_with_progress(&mut m, &key(), &params, &options(), &mut |_| {
            calls += 1;
            calls < stop_at
        });
        assert_eq!(r, Err(Error::Cancelled), "stop at report {stop_at}");
        assert_eq!(r.unwrap_err().code(), ErrorCode::Cancelled);
        assert_eq!(calls, stop_at, "no report after the cancelling one");
        assert!(bits(&m) == bits(&mesh), "stop at {stop_at}: the mesh moved");
        assert_eq!(m, mesh);
    }
    // Also with worker threads (a larger mesh, cancelled mid-way).
    let big = shapes::icosphere(6, 0.05, 50);
    let mut params = Params::calibrated();
    params.threads = 2;
    let mut m = big.clone();
    let r = seal_with_progress(&mut m, &key(), &params, &options(), &mut |f| f < 0.3);
    assert_eq!(r, Err(Error::Cancelled));
    assert!(bits(&m) == bits(&big), "2 threads: the mesh moved");
}

#[test]
fn a_cancelled_verify_returns_cancelled() {
    let mut sealed = shapes::icosphere(4, 0.05, 9);
    let params = Params::calibrated();
    seal_with(&mut sealed, &key(), &params, &options()).unwrap();
    let total = fractions(&mut |cb| {
        verify_with_progress(&sealed, &key(), &params, cb).unwrap();
    })
    .len();
    for stop_at in [1, total / 2, total - 1] {
        let mut calls = 0;
        let r = verify_with_progress(&sealed, &key(), &params, &mut |_| {
            calls += 1;
            calls < stop_at
        });
        assert_eq!(r.unwrap_err(), Error::Cancelled, "stop at report {stop_at}");
        assert_eq!(calls, stop_at);
    }
    // A wrong key and the paper scheme are cancellable too.
    let r = verify_with_progress(&sealed, &KeySet::from_secret([1; 32]), &params, &mut |_| {
        false
    });
    assert_eq!(r.unwrap_err(), Error::Cancelled);
    let paper = Params::paper();
    let mut p = shapes::icosphere(4, 0.05, 9);
    let before = p.clone();
    let r = seal_with_progress(&mut p, &key(), &paper, &SealOptions::default(), &mut |f| {
        f < 0.5
    });
    assert_eq!(r.unwrap_err(), Error::Cancelled);
    assert_eq!(p, before);
    let r = verify_with_progress(&sealed, &key(), &paper, &mut |_| false);
    assert_eq!(r.unwrap_err(), Error::Cancelled);
}

/// A seal that seals a moved mesh again (twins moved apart: a nearly flat
/// regular grid) reports through every pass, not only the first: the
/// longest stretch without a report is a small share of the call (it was
/// four fifths of it, every later pass silent at 99% and impossible to
/// cancel), and a cancel in a later pass leaves the mesh bit-identical.
#[test]
fn every_pass_of_a_seal_reports_and_can_be_cancelled() {
    let mesh = shapes::patch(48, 1, 1e-3, 5);
    let params = Params::calibrated();
    let mut seen: Vec<(std::time::Instant, f32)> = Vec::new();
    let start = std::time::Instant::now();
    let mut sealed = mesh.clone();
    let stats = seal_with_progress(&mut sealed, &key(), &params, &options(), &mut |f| {
        seen.push((std::time::Instant::now(), f));
        true
    })
    .unwrap();
    let end = std::time::Instant::now();
    assert!(stats.twin_edges_separated > 0, "one pass only: {stats:?}");
    let mut times: Vec<std::time::Instant> = vec![start];
    times.extend(seen.iter().map(|s| s.0));
    times.push(end);
    let longest = times
        .windows(2)
        .map(|w| w[1] - w[0])
        .max()
        .unwrap()
        .as_secs_f64();
    let total = (end - start).as_secs_f64();
    let fractions: Vec<f32> = seen.iter().map(|s| s.1).collect();
    check_fractions("seal of a regular grid", &fractions);
    eprintln!(
        "seal of a regular grid: {} twins moved apart, {} calls, longest gap {:.0} ms of {:.0} ms",
        stats.twin_edges_separated,
        fractions.len(),
        1e3 * longest,
        1e3 * total
    );
    assert!(
        longest < 0.4 * total,
        "longest gap {longest:.3} s of {total:.3} s"
    );
    // Cancelled in a later pass (past the first pass's half): unchanged.
    let mut cancelled = mesh.clone();
    let r = seal_with_progress(&mut cancelled, &key(), &params, &options(), &mut |f| {
        f < 0.6
    });
    assert!(matches!(r, Err(Error::Cancelled)), "{r:?}");
    assert_eq!(bits(&cancelled), bits(&mesh));
}
