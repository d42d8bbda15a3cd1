//! Figures like the thesis's (issue "Rerun recordings and figures"): `twin scenario
//! --plots` draws Fig. 6.2(a–f) for the mixed test and Fig. 6.1(a–f), (g–i) for a
//! single-axis test; `twin regress --plots DIR` draws Fig. 2.5 and Fig. 3.3. Each is a
//! real PNG of the documented size, named after the figure it mirrors, and the curves
//! are the study's own numbers.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use twin::output::plots;
use twin::scenario::Scenario;
use twin::study;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("twin-figures-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Width and height from a PNG's IHDR chunk, after checking the signature.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |k: usize| u32::from_be_bytes(bytes[k..k + 4].try_into().unwrap());
    (be(16), be(20))
}

fn twin(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_twin"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

#[test]
fn scenario_plots_mirror_fig_6_2() {
    let dir = scratch("mixed");
    let out = twin(&[
        "scenario",
        "scenarios/mixed6.toml",
        "--out",
        dir.to_str().unwrap(),
        "--plots",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in [
        "fig6_2a_ax",
        "fig6_2b_ay",
        "fig6_2c_az",
        "fig6_2d_wx",
        "fig6_2e_wy",
        "fig6_2f_wz",
    ] {
        assert_eq!(
            png_size(&dir.join(format!("{name}.png"))),
            (1200, 700),
            "{name}"
        );
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// Fig. 6.1: the moved axis and the three encoders, in the thesis's units, with the
/// study's own values (the expected signal in °/s is 30 sin 10t for the roll test).
#[test]
fn single_axis_figures_mirror_fig_6_1() {
    let model = common::sp100d();
    let mut scenario = Scenario::load(common::repo_path("scenarios/fig6_1d_roll.toml")).unwrap();
    scenario.profile.duration_s = 1.0;
    let s = study::run(
        &model,
        &scenario,
        10.0,
        study::Options {
            budget: false,
            ..Default::default()
        },
    )
    .unwrap();
    let figures = plots::study_figures(&model, &scenario, &s);
    let files: Vec<&str> = figures.iter().map(|f| f.file.as_str()).collect();
    assert_eq!(
        files,
        [
            "fig6_1d_roll.png",
            "fig6_1g_leg1_encoder.png",
            "fig6_1h_leg2_encoder.png",
            "fig6_1i_leg3_encoder.png"
        ]
    );
    let roll = &figures[0];
    assert_eq!(roll.y_label, "wx (°/s)");
    let expected = &roll.series[0];
    let peak = expected
        .points
        .iter()
        .map(|p| p.1.abs())
        .fold(0.0, f64::max);
    assert!((peak - 30.0).abs() < 0.05, "peak {peak} °/s");
    assert_eq!(expected.points.len(), s.rows.len());
    assert!(
        roll.series.iter().all(|l| !l.name.is_empty()),
        "a legend for every line"
    );
    let dir = scratch("single");
    let written = plots::render_all(&figures, &dir).unwrap();
    for path in written {
        assert_eq!(png_size(&path), (1200, 700));
    }
}

#[test]
fn regress_plots_draw_chapters_2_and_3() {
    let dir = scratch("regress");
    let out = twin(&["regress", "--plots", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "report.json")
        .collect();
    names.sort();
    // The figures, and report.json (the regression rows and the folder's file list).
    assert_eq!(names.len(), 2 + 6 + 16, "{names:?}");
    assert!(names.contains(&"fig2_5b_case1.png".to_string()));
    assert!(names.contains(&"fig2_5i_case3_theta3.png".to_string()));
    assert!(names.contains(&"fig3_3r_case4_pz.png".to_string()));
    for n in &names {
        png_size(&dir.join(n));
    }
}

/// A rehearsal's figures (issue #17): per axis the flight on a panel of its own above
/// the cue and the record (the flight's 128 m/s² must not flatten the rig's 1 m/s²),
/// the window's events as labelled lines, each bound's stretches shaded and named;
/// and the whole flight with the window played. Real PNGs of the documented size.
#[test]
fn rehearsal_figures_show_the_flight_and_the_rig_each_on_its_own_scale() {
    let model = common::sp100d();
    let base = Scenario::load(common::repo_path("scenarios/rehearse.toml")).unwrap();
    let flight = twin::flight::Flight::load(
        common::repo_path("assets/flights/sample_openrocket.csv"),
        Default::default(),
    )
    .unwrap();
    let r = twin::rehearse::run(&model, flight, &base, 0.0).unwrap();
    let figures = plots::rehearsal_figures(&r);
    let names: Vec<&str> = figures.iter().map(|f| f.file.as_str()).collect();
    assert_eq!(
        names,
        [
            "rehearsal_ax.png",
            "rehearsal_ay.png",
            "rehearsal_az.png",
            "rehearsal_wx.png",
            "rehearsal_wy.png",
            "rehearsal_wz.png",
            "rehearsal_flight.png"
        ]
    );
    let peak = |s: &plots::Series| s.points.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    let az = &figures[2];
    assert!(az.series[0].name.contains("in flight"));
    let below = az.below.as_ref().expect("the rig on a panel of its own");
    assert!(below.series[0].name.contains("recorded on the rig"));
    assert!(below.series[1].name.contains("the cue at the sensor"));
    // The flight's boost is two orders of magnitude above what the rig plays.
    assert!(peak(&az.series[0]) > 20.0 * peak(&below.series[1]));
    assert_eq!(az.marks.len(), r.events.len());
    assert!(az.marks.iter().any(|m| m.label == "BURNOUT"));
    for b in &r.bounds {
        assert!(az.spans.iter().any(|s| s.name == b.name), "{}", b.name);
    }
    let overview = &figures[6];
    assert_eq!(overview.x_label, "flight time (s)");
    // The window chosen from the flight: 0.5 s before lift-off (0.022 s, clamped to
    // the file's start) to 1 s after burnout (2.5 s).
    assert!(
        overview.spans[0].name.starts_with("played: 0.00–3.50 s"),
        "{}",
        overview.spans[0].name
    );
    assert_eq!(overview.marks.len(), r.flight.events.len());
    let dir = scratch("rehearsal");
    for path in plots::render_all(&figures, &dir).unwrap() {
        assert_eq!(png_size(&path), (1200, 700));
    }
}
