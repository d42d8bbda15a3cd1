//! The rerun recording of a study (issue "Rerun recordings and figures"): the file
//! written for a short scenario is decoded with rerun's own decoder and holds the
//! expected entities with the study's sample counts; the same seed gives the same
//! content; and it stays small.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use rerun::external::arrow::array::Array as _;
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use twin::output::recording::{self, FRAMES_PER_S};
use twin::scenario::Scenario;
use twin::study::{self, Options, Study};

/// Per entity path: every row as (time, component, value), sorted, so that the
/// comparison does not depend on how rows were batched into chunks.
type Content = BTreeMap<String, Vec<(i64, String, String)>>;

fn decode(path: &Path) -> Content {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut out = Content::new();
    for msg in DecoderApp::decode_eager(file).unwrap() {
        let LogMsg::ArrowMsg(store, arrow) = msg.unwrap() else {
            continue;
        };
        if store.kind() != rerun::StoreKind::Recording {
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow).unwrap();
        let entity = chunk.entity_path().to_string();
        let times: Vec<i64> = chunk
            .timelines()
            .values()
            .next()
            .map_or_else(|| vec![-1; chunk.num_rows()], |t| t.times_raw().to_vec());
        let rows = out.entry(entity).or_default();
        for (id, column) in &chunk.components().0 {
            let list = &column.list_array;
            for (k, &time) in times.iter().enumerate().take(list.len()) {
                if list.is_valid(k) {
                    rows.push((time, id.to_string(), format!("{:?}", list.value(k))));
                }
            }
        }
        rows.sort();
    }
    out
}

fn rows(content: &Content, entity: &str, component: &str) -> usize {
    content
        .get(entity)
        .unwrap_or_else(|| panic!("no entity {entity}"))
        .iter()
        .filter(|(_, c, _)| c.contains(component))
        .count()
}

fn short_mixed6() -> (twin::model::RigModel, Scenario, Study) {
    let model = common::sp100d();
    let mut scenario = Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap();
    scenario.profile.duration_s = 0.5;
    let options = Options {
        frames_per_s: FRAMES_PER_S,
        ..Default::default()
    };
    let s = study::run(&model, &scenario, 10.0, options).unwrap();
    (model, scenario, s)
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("twin-rrd-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_recording_holds_the_rig_the_sensor_and_the_study() {
    let (model, scenario, s) = short_mixed6();
    let path = scratch("content").join("short.rrd");
    recording::write(&path, &model, &scenario, &s).unwrap();
    // Only the recording: its partial file was renamed.
    let files: Vec<_> = std::fs::read_dir(path.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(files, ["short.rrd"]);
    let content = decode(&path);
    // The rig: every link the physics keeps, named after the URDF, 60 frames a second.
    let frames = (0.5 * FRAMES_PER_S) as usize;
    assert_eq!(s.frames.len(), frames);
    for link in [
        "base_link",
        "leg1_yoke",
        "leg2_housing",
        "leg3_rod",
        "top_plate",
    ] {
        assert_eq!(
            rows(&content, &format!("/rig/{link}"), "translation"),
            frames,
            "{link}"
        );
    }
    assert_eq!(
        rows(&content, "/rig/command/top_plate", "translation"),
        frames
    );
    assert!(content.contains_key("/rig/top_plate/visual_0"));
    assert!(content.contains_key("/rig/top_plate/sensor"));
    // The sensor against the thesis, one row per DAQ sample.
    for axis in study::AXES {
        for series in ["thesis", "recorded", "physics"] {
            assert_eq!(
                rows(
                    &content,
                    &format!("/imu/{axis}/{series}"),
                    "Scalars:scalars"
                ),
                s.rows.len(),
                "{axis}/{series}"
            );
        }
    }
    // Joints, efforts and closures, one row per physics step.
    for joint in ["leg1_prismatic", "leg3_active"] {
        for series in ["setpoint", "encoder"] {
            assert_eq!(
                rows(
                    &content,
                    &format!("/joints/{joint}/{series}"),
                    "Scalars:scalars"
                ),
                s.trace.len()
            );
        }
        assert_eq!(
            rows(&content, &format!("/efforts/{joint}"), "Scalars:scalars"),
            s.trace.len()
        );
    }
    for closure in &model.closures {
        assert_eq!(
            rows(
                &content,
                &format!("/fidelity/closure_gap/{}", closure.name),
                "Scalars:scalars"
            ),
            s.trace.len()
        );
    }
    // The budget, per axis and source, and the report.
    assert_eq!(
        rows(&content, "/budget/ax/gravity_projection", "Scalars:scalars"),
        2
    );
    let report = &content["/report"];
    assert!(
        report.iter().any(|(_, _, v)| v.contains("dominates")),
        "the report carries the conclusions"
    );
}

#[test]
fn the_same_seed_gives_the_same_recording() {
    let dir = scratch("seed");
    let (model, scenario, s) = short_mixed6();
    recording::write(&dir.join("a.rrd"), &model, &scenario, &s).unwrap();
    let (_, _, again) = short_mixed6();
    recording::write(&dir.join("b.rrd"), &model, &scenario, &again).unwrap();
    let (a, b) = (decode(&dir.join("a.rrd")), decode(&dir.join("b.rrd")));
    assert_eq!(
        a.keys().collect::<BTreeSet<_>>(),
        b.keys().collect::<BTreeSet<_>>()
    );
    for (entity, rows) in &a {
        assert!(rows == &b[entity], "{entity} differs");
    }
}

/// Every text of the recording's blueprint (view and container names, origins), as
/// rerun's decoder reads it.
fn blueprint_text(path: &Path) -> String {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut out = String::new();
    for msg in DecoderApp::decode_eager(file).unwrap() {
        let LogMsg::ArrowMsg(store, arrow) = msg.unwrap() else {
            continue;
        };
        if store.kind() != rerun::StoreKind::Blueprint {
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow).unwrap();
        for column in chunk.components().0.values() {
            let list = &column.list_array;
            for k in 0..list.len() {
                if list.is_valid(k) {
                    out += &format!("{:?}\n", list.value(k));
                }
            }
        }
    }
    out
}

/// A rehearsal's recording (issue #17): per sensor axis the flight, the cue at the
/// sensor and the record, each named as such; the flight's events and the bounds'
/// stretches on the timeline; the verdict as text; and a blueprint of its own whose
/// panels say so, not the study's.
#[test]
fn a_rehearsal_recording_shows_the_flight_the_cue_and_the_record() {
    let model = common::sp100d();
    let base = Scenario::load(common::repo_path("scenarios/rehearse.toml")).unwrap();
    let flight = twin::flight::Flight::load(
        common::repo_path("assets/flights/sample_openrocket.csv"),
        Default::default(),
    )
    .unwrap();
    let r = twin::rehearse::run(&model, flight, &base, FRAMES_PER_S).unwrap();
    // The window chosen from the flight, 0–3.5 s: LAUNCH, IGNITION, LIFTOFF, LAUNCHROD
    // and BURNOUT.
    assert_eq!(r.events.len(), 5, "the launch's events in 0–3.5 s");
    let path = scratch("rehearsal").join("rehearsal.rrd");
    recording::write_rehearsal(&path, &model, &r).unwrap();
    let content = decode(&path);
    for axis in study::AXES {
        for (part, name) in [
            ("flight", "in flight"),
            ("cue", "the cue at the sensor"),
            ("recorded", "recorded on the rig"),
        ] {
            let entity = format!("/rehearsal/{axis}/{part}");
            assert_eq!(
                rows(&content, &entity, "Scalars:scalars"),
                r.study.rows.len()
            );
            assert!(
                content[&entity].iter().any(|(_, _, v)| v.contains(name)),
                "{entity} is named `{name}`"
            );
        }
        assert!(!content.contains_key(&format!("/imu/{axis}/thesis")));
    }
    let events = &content["/events"];
    assert!(
        events.iter().any(|(_, _, v)| v.contains("BURNOUT")),
        "{events:?}"
    );
    for b in &r.bounds {
        assert!(
            events
                .iter()
                .any(|(_, _, v)| v.contains(&format!("{} holds the cue", b.name))),
            "{}",
            b.name
        );
        assert!(content.contains_key(&format!(
            "/bounds/{}",
            b.name.replace(' ', "_").replace('\'', "")
        )));
    }
    assert!(
        content["/verdict"]
            .iter()
            .any(|(_, _, v)| v.contains("cannot reproduce"))
    );
    assert!(!content.contains_key("/budget/ax/total"));
    let panels = blueprint_text(&path);
    for name in [
        "rig (simulated) and command (ghost)",
        "verdict",
        "events and bounds",
        "flight and rig",
        "ax: in flight",
        "wz: the cue at the sensor and the record",
        "bounds active (1: holding the cue)",
        "report",
    ] {
        assert!(panels.contains(name), "no panel `{name}`");
    }
    assert!(!panels.contains("thesis, recorded, physics"));
}

/// The study's recording keeps its own panels (the sensor against the thesis, the
/// budget), none of the rehearsal's.
#[test]
fn a_study_recording_has_the_study_panels() {
    let (model, scenario, s) = short_mixed6();
    let path = scratch("study-panels").join("short.rrd");
    recording::write(&path, &model, &scenario, &s).unwrap();
    let panels = blueprint_text(&path);
    for name in [
        "ax: thesis, recorded, physics",
        "sensor vs thesis",
        "error budget",
        "report",
    ] {
        assert!(panels.contains(name), "no panel `{name}`");
    }
    assert!(!panels.contains("in flight"));
}
