//! The command line: exit codes, messages and summary.json.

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

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("hfdem-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn list_names_every_case() {
    let (code, out, _) = xtask(&["list"]);
    assert_eq!(code, 0);
    for case in [
        "collision-pair",
        "gravity-packing",
        "restitution-dry",
        "rough-wall-slide",
    ] {
        assert!(
            out.lines().any(|l| l.starts_with(case)),
            "{case} missing from:\n{out}"
        );
    }
}

#[test]
fn passing_run_exits_0_and_writes_summary() {
    let dir = tmp("pass");
    let (code, out, err) = xtask(&["run", "collision-pair", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}\n{err}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "case",
        "wall_s",
        "steps",
        "sim_time_s",
        "particles",
        "threads",
        "dt_s",
        "dt_bound",
        "fingerprint",
        "metrics",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}: {s}");
    }
    assert_eq!(s["case"], "collision-pair");
    let m = &s["metrics"][0];
    for key in [
        "name",
        "unit",
        "value",
        "reference",
        "rel_error",
        "tolerance",
        "pass",
    ] {
        assert!(m.get(key).is_some(), "metric lacks {key}: {m}");
    }
    assert!(s["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .any(|m| m["reference"].is_null()));
}

#[test]
fn failing_metric_exits_1() {
    let dir = tmp("fail");
    let (code, out, _) = xtask(&[
        "run",
        "collision-pair",
        "--set",
        "setup.energy_tolerance=1e-12",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("FAIL"));
}

#[test]
fn bad_inputs_exit_2_with_a_message() {
    let dir = tmp("bad");
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/collision-pair.ron"
    ))
    .unwrap();
    let neg = dir.join("negative.ron");
    std::fs::write(&neg, src.replace("radii_m: (1e-3", "radii_m: (-1e-3")).unwrap();
    let broken = dir.join("broken.ron");
    std::fs::write(&broken, src.replace("friction: 0.3,", "friction: 0.3 0.2,")).unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["run".into(), neg.display().to_string()],
            "setup.radii_m.0",
        ),
        (
            vec!["run".into(), broken.display().to_string()],
            "broken.ron:",
        ),
        (
            vec![
                "run".into(),
                "collision-pair".into(),
                "--set".into(),
                "material.density_kg_m3=0".into(),
            ],
            "material.density_kg_m3",
        ),
        (
            vec![
                "run".into(),
                "collision-pair".into(),
                "--set".into(),
                "contact.dampng_ratio=0.3".into(),
            ],
            "contact.damping_ratio",
        ),
        (
            vec![
                "run".into(),
                "collision-pair".into(),
                "--set".into(),
                "contact.damping_ratio=[1,2]".into(),
            ],
            "contact.damping_ratio",
        ),
        (vec!["run".into(), "no-such-case".into()], "available"),
        // --record-every is record_every_steps: darcy records nothing and refuses it
        (
            vec![
                "run".into(),
                "darcy-permeability".into(),
                "--record".into(),
                dir.join("d.mcap").display().to_string(),
                "--record-every".into(),
                "5".into(),
            ],
            "record_every_steps: the darcy-permeability case",
        ),
        (
            vec![
                "run".into(),
                "collision-pair".into(),
                "--record-every".into(),
                "5".into(),
            ],
            "without --record",
        ),
    ];
    for (args, expect) in cases {
        let a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        let (code, out, err) = xtask(&a);
        assert_eq!(code, 2, "{args:?}: {out}{err}");
        assert!(
            err.contains(expect),
            "{args:?}: expected `{expect}` in: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn non_finite_and_unbounded_inputs_exit_2_naming_the_field_and_range() {
    let dir = tmp("non-finite");
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/collision-pair.ron"
    ))
    .unwrap();
    let nan = dir.join("nan.ron");
    std::fs::write(
        &nan,
        src.replace("energy_tolerance: 1e-3", "energy_tolerance: NaN"),
    )
    .unwrap();
    let nan = nan.display().to_string();
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec![
                "run",
                "collision-pair",
                "--set",
                "setup.radii_m=[NaN, 1e-3]",
            ],
            vec![
                "--set setup.radii_m=[NaN, 1e-3]",
                "setup.radii_m.0",
                "> 0 m",
            ],
        ),
        (
            vec![
                "run",
                "collision-pair",
                "--set",
                "material.density_kg_m3=inf",
            ],
            vec!["material.density_kg_m3", "= inf", "> 0 kg/m^3"],
        ),
        (
            vec!["run", &nan, "--set", "setup.impact_angle_deg=40"],
            vec!["nan.ron:", "setup.energy_tolerance", "= NaN", "(0, 1]"],
        ),
        // refused before anything is allocated
        (
            vec![
                "run",
                "gravity-packing",
                "--set",
                "setup.count=100000000000",
            ],
            vec!["setup.count", "= 100000000000", "1 to 10000000 particles"],
        ),
        (
            vec![
                "run",
                "collision-pair",
                "--set",
                "setup.energy_tolerance=1e9",
            ],
            vec!["setup.energy_tolerance", "(0, 1]"],
        ),
    ];
    for (args, expect) in cases {
        let (code, out, err) = xtask(&args);
        assert_eq!(code, 2, "{args:?}: {out}{err}");
        for e in expect {
            assert!(err.contains(e), "{args:?}: expected `{e}` in: {err}");
        }
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn sigint_stops_the_run_and_leaves_a_readable_recording() {
    let dir = tmp("sigint");
    let file = dir.join("run.mcap");
    let child = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args([
            "run",
            "gravity-packing",
            "--set",
            "setup.count=2000",
            "--set",
            "setup.settle_time_s=100",
            "--set",
            "setup.rest_energy_ratio=1e-30",
        ])
        .args([
            "--record",
            file.to_str().unwrap(),
            "--record-every",
            "200",
            "--out",
            dir.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until a few frames are on disk, then interrupt.
    let t0 = std::time::Instant::now();
    while std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0) < 2_000_000 {
        assert!(t0.elapsed().as_secs() < 120, "no recording appeared");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let rec = hfdem_record::read(&file).unwrap();
    assert!(
        rec.complete,
        "the interrupted run must close its file (summary and footer)"
    );
    assert!(rec.truncated_by.is_none());
    assert!(rec.frames.len() >= 2);
    assert_eq!(rec.frames.len(), rec.topics["/scene"].count);
    assert!(rec.frames.iter().all(|f| f.x_m.len() == 2000));
}

/// `calibrate` on a small specimen: a reachable target (E and sigma_t) converges within 5 %
/// and writes a rock file the ucs case reads back to the same E; an out-of-reach UCS / sigma_t
/// is reported as such with exit code 1.
#[test]
fn calibrate_reaches_a_reachable_target_and_names_an_unreachable_one() {
    let d = tmp("calibrate");
    let sets = [
        "setup.specimen.seeds=[3]".to_string(),
        "setup.specimen.genesis.width_m=0.012".into(),
        "setup.specimen.genesis.height_m=0.024".into(),
        "setup.specimen.genesis.radii.min_radius_m=0.6e-3".into(),
        format!("setup.specimen.file=\"{}/ucs-{{seed}}.json\"", d.display()),
    ];
    let rock = d.join("rock.ron");
    let mut args = vec![
        "calibrate".to_string(),
        "--target".into(),
        "E=10e9,sigma_t=5e6".into(),
        "--out".into(),
        rock.display().to_string(),
    ];
    for s in &sets {
        args.push("--set".into());
        args.push(s.clone());
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, out, err) = xtask(&refs);
    assert_eq!(code, 0, "stdout:\n{out}\nstderr:\n{err}");
    assert!(out.contains("all targets within 5 %"), "{out}");
    let text = std::fs::read_to_string(&rock).unwrap();
    assert!(text.contains("all targets within the tolerance"), "{text}");
    // the ucs case with that rock measures E within 5 % of the target
    let ron_path = rock.display().to_string();
    let mut run = vec![
        "run".to_string(),
        "ucs".into(),
        "--out".into(),
        d.join("ucs-run").display().to_string(),
        "--set".into(),
        format!("setup.rock_file=\"{ron_path}\""),
        "--set".into(),
        "setup.with_tension=false".into(),
    ];
    for s in &sets {
        run.push("--set".into());
        run.push(s.clone());
    }
    let refs: Vec<&str> = run.iter().map(String::as_str).collect();
    let (_, _, err) = xtask(&refs);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("ucs-run/summary.json")).unwrap())
            .unwrap_or_else(|e| panic!("{e}\n{err}"));
    let e = summary["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"].as_str().unwrap().starts_with("E (mean"))
        .and_then(|m| m["value"].as_f64())
        .expect("an E metric");
    assert!(
        (e / 10.0 - 1.0).abs() <= 0.05,
        "E = {e} GPa from the calibrated rock"
    );
    // UCS / sigma_t = 20 is beyond a 2D parallel-bond model
    let mut args = vec![
        "calibrate".to_string(),
        "--target".into(),
        "sigma_t=5e6,ucs=100e6".into(),
        "--out".into(),
        d.join("rock-20.ron").display().to_string(),
    ];
    for s in &sets {
        args.push("--set".into());
        args.push(s.clone());
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, out, _) = xtask(&refs);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("cannot be reached"), "{out}");
}

/// A sweep whose points all fail (confinement held to an unreachable criterion on a small
/// block) still writes its table and the CSV of each figure (no PNG: nothing to plot) and
/// exits 1 for the failed points, not 2.
#[test]
fn a_sweep_of_failed_points_writes_its_table_and_exits_1() {
    let dir = tmp("failed-sweep");
    let file = format!(
        "setup.base.specimen.file=\"{}/block-{{seed}}.json\"",
        dir.display()
    );
    let args = [
        "run",
        "hydrofrac-viscosity",
        "--out",
        dir.to_str().unwrap(),
        "--set",
        "setup.base.specimen.genesis.width_m=0.03",
        "--set",
        "setup.base.specimen.genesis.height_m=0.03",
        "--set",
        &file,
        "--set",
        "setup.base.borehole_radius_m=4e-3",
        "--set",
        "setup.base.tension=Given(tensile_strength_pa: 3.6e6)",
        "--set",
        "setup.base.specimen.genesis.radii.min_radius_m=0.8e-3",
        "--set",
        "setup.base.specimen.genesis.stress_install=Servo",
        "--set",
        "setup.base.start.max_steps=1000",
        "--set",
        "setup.base.start.unbalanced_force_ratio=1e-12",
        "--set",
        "setup.viscosities_pa_s=[1e-3]",
        "--set",
        "setup.apertures_m=[0.0]",
    ];
    let (code, out, err) = xtask(&args);
    assert_eq!(code, 1, "{out}\n{err}");
    assert!(out.contains("no PNG: nothing to plot"), "{out}");
    let table = std::fs::read_to_string(dir.join("viscosity-sweep.csv")).unwrap();
    assert!(
        table.lines().nth(1).is_some_and(|l| l.contains("failed: ")),
        "{table}"
    );
    assert!(dir.join("breakdown-vs-viscosity.csv").exists());
}

#[test]
fn bench_refuses_a_set_without_hydrofrac() {
    let (code, _, err) = xtask(&["bench", "--set", "setup.x=1"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--set setup.x=1") && err.contains("--hydrofrac"),
        "{err}"
    );
}

#[test]
fn a_recorded_thermal_run_replays_its_temperatures_and_a_dry_one_says_it_has_none() {
    let dir = tmp("thermal-replay");
    let mcap = dir.join("conduction.mcap");
    let m = mcap.to_str().unwrap();
    // the coarse strip (2 mm disks: 141 of them, a few thousand steps)
    let (code, out, err) = xtask(&[
        "run",
        "conduction-1d",
        "--set",
        "setup.radius_m=2e-3",
        "--record",
        m,
        "--record-every",
        "500",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let rec = hfdem_record::read(&mcap).unwrap();
    assert!(rec.complete);
    assert!(rec.frames.len() >= 4, "{} frames", rec.frames.len());
    for f in &rec.frames {
        let t = f
            .temperatures_k()
            .expect("every frame carries temperatures");
        assert_eq!(t.len(), f.x_m.len());
        // between the held 0 C and 100 C
        assert!(t.iter().all(|&k| (273.15..=373.15).contains(&k)), "{t:?}");
    }
    // the last frame of the first sub-run (the strip held at both ends; the semi-infinite
    // variant follows as run 1): the held rows at their temperatures, the others in between
    let k = rec.frames.iter().rposition(|f| f.run == 0).unwrap();
    assert!(rec.frames[k].step > 0);
    let t = rec.frames[k].temperatures_k().unwrap();
    assert!(t.contains(&373.15) && t.contains(&273.15), "{t:?}");
    assert!(t.iter().any(|&x| x != 273.15 && x != 293.15 && x != 373.15));

    let (code, out, _) = xtask(&["inspect", m]);
    assert_eq!(code, 0);
    assert!(
        out.contains("fields: speed") && out.contains("temperature"),
        "{out}"
    );

    let png = dir.join("temperature.png");
    let (code, out, err) = xtask(&[
        "replay",
        m,
        "--frame",
        &k.to_string(),
        "--field",
        "temperature",
        "--png",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        png.display()
    );
    let range = format!(
        "temperature in [{}, {}] K",
        hfdem_viz::format_number(273.15),
        hfdem_viz::format_number(373.15)
    );
    assert!(out.contains(&range), "{out}");

    // a recording without temperatures: exit 2, naming the fields it has
    let dry = dir.join("pair.mcap");
    let (code, out, err) = xtask(&[
        "run",
        "collision-pair",
        "--record",
        dry.to_str().unwrap(),
        "--out",
        dir.join("pair").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let never = dir.join("never.png");
    let (code, _, err) = xtask(&[
        "replay",
        dry.to_str().unwrap(),
        "--field",
        "temperature",
        "--png",
        never.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("no `temperature` field") && err.contains("valid fields: speed, vx"),
        "{err}"
    );
    assert!(!never.exists());
}
