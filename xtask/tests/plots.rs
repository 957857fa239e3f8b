//! Series files of `run`, `converge` tables and plots, `replay` pictures and their errors.

use std::path::{Path, PathBuf};
use std::process::Command;

fn xtask(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .expect("xtask runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hfdem-plots-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Width and height from a PNG's signature and IHDR chunk.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert_eq!(&b[12..16], b"IHDR");
    let be = |s: &[u8]| u32::from_be_bytes([s[0], s[1], s[2], s[3]]);
    (be(&b[16..20]), be(&b[20..24]))
}

fn scenario(case: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(format!("{case}.ron"))
}

#[test]
fn run_writes_each_series_as_csv_and_png() {
    let dir = tmp("series");
    let (code, out, err) = xtask(&["run", "restitution-dry", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}\n{err}");
    for beta in ["0", "0.1", "0.3", "0.6"] {
        let csv = dir.join(format!("height-beta-{beta}.csv"));
        let text =
            std::fs::read_to_string(&csv).unwrap_or_else(|e| panic!("{}: {e}", csv.display()));
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some("time [s],gap (centre height - radius) [m]")
        );
        let rows: Vec<(f64, f64)> = lines
            .map(|l| {
                let (a, b) = l.split_once(',').unwrap();
                (a.parse().unwrap(), b.parse().unwrap())
            })
            .collect();
        assert!(
            rows.len() > 100 && rows.len() <= 2000,
            "{} rows",
            rows.len()
        );
        assert!(rows.windows(2).all(|w| w[1].0 > w[0].0), "time increases");
        // It starts above the wall, dips into it (overlap) and ends free again.
        assert!(rows[0].1 > 0.0);
        assert!(rows.iter().any(|r| r.1 < 0.0));
        assert!(rows.last().unwrap().1 >= 0.0);
        assert!(out.contains(&format!("height-beta-{beta}.png")), "{out}");
        assert_eq!(
            png_size(&dir.join(format!("height-beta-{beta}.png"))),
            (900, 600)
        );
    }
}

#[test]
fn run_writes_the_e_of_st_figure_as_csv_and_png() {
    // a reduced restitution-wet sweep: two viscosities, St from 5 to 100 (St_c bisected to
    // 0.5 %, so that every judged metric passes)
    let dir = tmp("figure");
    let (code, out, err) = xtask(&[
        "run",
        "restitution-wet",
        "--set",
        "setup.viscosities_pa_s=[0.01, 0.025]",
        "--set",
        "setup.stokes_numbers=[5, 20, 50, 100]",
        "--set",
        "setup.compare_at_stokes=[50, 100]",
        "--set",
        "setup.critical_stokes_iterations=8",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let csv = dir.join("e-over-e-dry-vs-stokes.csv");
    assert!(out.contains(&format!("figure: {}", csv.display())), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("curve,St = m v / (6 pi mu a^2),e/e_dry"));
    let mut rows: std::collections::BTreeMap<String, Vec<(f64, f64)>> = Default::default();
    for l in lines {
        // the label may be quoted (it can hold commas); the numbers are the last two fields
        let (rest, y) = l.rsplit_once(',').unwrap();
        let (label, x) = rest.rsplit_once(',').unwrap();
        rows.entry(label.trim_matches('"').to_string())
            .or_default()
            .push((x.parse().unwrap(), y.parse().unwrap()));
    }
    // every viscosity's measured points (St = 100 needs 10.6 m/s at 0.025 Pa s, above the case's
    // 10 m/s limit), and the three references on a fine grid over 5..100
    assert_eq!(rows["mu = 0.01 Pa s"].len(), 4);
    assert_eq!(rows["mu = 0.025 Pa s"].len(), 3);
    let legendre = &rows["Legendre et al. 2006: exp(-35/St)"];
    assert_eq!(legendre.len(), 241);
    assert_eq!((legendre[0].0, legendre[240].0), (5.0, 100.0));
    for &(st, y) in legendre {
        assert!((y - (-35.0 / st).exp()).abs() < 1e-15, "{st}: {y}");
    }
    let fit = &rows["simple fit: 1 - St_c/St, St_c = 10"];
    assert!(fit.iter().all(|&(st, y)| y == (1.0 - 10.0 / st).max(0.0)));
    let theory = rows
        .keys()
        .find(|k| k.starts_with("film theory"))
        .expect("the film theory curve");
    assert_eq!(rows[theory].len(), 241);
    // e/e_dry at St = 100 lies on the film theory (the case judges it to 2 %)
    let at = |pts: &Vec<(f64, f64)>, st: f64| pts.iter().find(|p| p.0 == st).unwrap().1;
    let th = rows[theory].last().unwrap().1;
    assert!((at(&rows["mu = 0.01 Pa s"], 100.0) / th - 1.0).abs() < 0.02);
    assert_eq!(
        png_size(&dir.join("e-over-e-dry-vs-stokes.png")),
        (900, 600)
    );
}

#[test]
fn converge_shows_the_restitution_error_falling_with_the_step() {
    let dir = tmp("converge");
    let (code, out, err) = xtask(&[
        "converge",
        "restitution-dry",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let csv = std::fs::read_to_string(dir.join("convergence.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "level",
        "time.safety_factor",
        "wall_s",
        "steps",
        "e(beta=0.6) rel_error",
    ] {
        assert!(head.contains(&col), "{col} missing from {head:?}");
    }
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 5, "the file declares 5 levels");
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let h: Vec<f64> = rows.iter().map(|r| r[col("time.safety_factor")]).collect();
    assert!(
        h.windows(2).all(|w| w[1] < w[0]),
        "the ladder refines: {h:?}"
    );
    // The worst error over the damping ratios falls as the step shrinks (by 16x in h).
    let errs: Vec<usize> = head
        .iter()
        .enumerate()
        .filter(|(_, c)| c.ends_with("rel_error"))
        .map(|(k, _)| k)
        .collect();
    let worst = |r: &Vec<f64>| errs.iter().map(|&k| r[k]).fold(0.0, f64::max);
    let (coarse, fine) = (worst(&rows[0]), worst(&rows[4]));
    assert!(fine < 0.25 * coarse, "worst error {coarse} -> {fine}");
    // Without damping the error falls at every level, at about second order.
    let e0: Vec<f64> = rows.iter().map(|r| r[col("e(beta=0) rel_error")]).collect();
    assert!(e0.windows(2).all(|w| w[1] < w[0]), "{e0:?}");
    // the metric's lines: its errors, its values against the finest level, its orders
    let lines: Vec<&str> = out
        .lines()
        .filter(|l| l.starts_with("e(beta=0) "))
        .collect();
    assert_eq!(lines.len(), 3, "{out}");
    assert!(lines[1].ends_with("(+0.00e0)"), "{}", lines[1]);
    assert!(lines[2].contains("0-1: "), "{}", lines[2]);
    assert_eq!(png_size(&dir.join("convergence.png")), (900, 600));
}

#[test]
fn converge_marks_momentum_at_round_off_and_needs_a_ladder() {
    let dir = tmp("converge-pair");
    let (code, out, err) = xtask(&[
        "converge",
        "collision-pair",
        "--set",
        r#"convergence.levels=[["time.safety_factor=0.008"],["time.safety_factor=0.004"]]"#,
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let line = out
        .lines()
        .rfind(|l| l.starts_with("linear momentum"))
        .unwrap();
    assert!(line.contains("n/a (at round-off)"), "{line}");
    let line = out
        .lines()
        .rfind(|l| l.starts_with("energy balance"))
        .unwrap();
    assert!(
        line.contains("0-1: 1.0") || line.contains("0-1: 0.9"),
        "{line}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("convergence.csv"))
            .unwrap()
            .lines()
            .count(),
        3
    );

    let (code, _, err) = xtask(&["converge", "gravity-packing"]);
    assert_eq!(code, 2);
    assert!(err.contains("no convergence ladder"), "{err}");
}

#[test]
fn replay_renders_a_recorded_frame_and_rejects_bad_requests() {
    let dir = tmp("replay");
    let mcap = dir.join("pair.mcap");
    let sets = vec!["record_every_steps=500".to_string()];
    let loaded = hfdem_scenario::load(&scenario("collision-pair"), &sets).unwrap();
    let opts = hfdem_scenario::RunOptions {
        record: Some(mcap.clone()),
        ..Default::default()
    };
    hfdem_scenario::run_with(&loaded, &opts, &mut |_| {}).unwrap();
    let frames = hfdem_record::read(&mcap).unwrap().frames.len();
    assert!(frames >= 3, "{frames} frames");
    let m = mcap.to_str().unwrap();

    let png = dir.join("frame1.png");
    let (code, out, err) = xtask(&[
        "replay",
        m,
        "--frame",
        "1",
        "--png",
        png.to_str().unwrap(),
        "--size",
        "640x480",
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert_eq!(png_size(&png), (640, 480));

    let png = dir.join("by-time.png");
    let (code, out, err) = xtask(&[
        "replay",
        m,
        "--time",
        "1e-4",
        "--field",
        "spin",
        "--png",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert_eq!(png_size(&png), (1000, 800));

    let (code, _, err) = xtask(&["replay", m, "--frame", &frames.to_string()]);
    assert_eq!(code, 2);
    assert!(
        err.contains(&format!("valid frames 0..={}", frames - 1)),
        "{err}"
    );

    let (code, _, err) = xtask(&["replay", m, "--field", "temperature"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("no `temperature` field") && err.contains("valid fields: speed"),
        "{err}"
    );

    let (code, _, err) = xtask(&["replay", dir.join("missing.mcap").to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("missing.mcap"), "{err}");

    let junk = dir.join("junk.mcap");
    std::fs::write(&junk, "not an MCAP file").unwrap();
    let (code, _, err) = xtask(&["replay", junk.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("junk.mcap"), "{err}");
}
