//! No panic on any input (issue #15): the scenario, URDF (with twin's extension),
//! flight and hardware-record parsers on arbitrary bytes and on mutations of the repository's own valid
//! files (bytes deleted, inserted, replaced; numbers swapped for extreme ones). Every
//! input must give a value or an error, never a panic; what parses must also survive
//! what runs next without running physics (the cost estimate, the flight's window check
//! and interpolation).
//!
//! CI runs [`CI_CASES`] cases per property; the long local run that found nothing more
//! is `PROPTEST_CASES=20000 cargo test --release --test fuzz_parsers` (README).

mod common;

use proptest::prelude::*;
use twin::flight::{Flight, RocketAxis};
use twin::model::RigModel;
use twin::scenario::Scenario;

/// Cases per property in CI.
const CI_CASES: u32 = 48;

fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(CI_CASES);
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Values a careless or hostile edit puts where a number was.
const NUMBERS: [&str; 12] = [
    "0", "-0", "-1", "1e308", "-1e308", "1e-320", "nan", "inf", "1e7", "0.001", "3", "\"x\"",
];

/// One edit of `text`: delete, insert or replace a stretch (at a char boundary), or
/// swap a number for one of [`NUMBERS`].
#[derive(Clone, Debug)]
enum Edit {
    Delete(usize, usize),
    Insert(usize, String),
    Number(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), 1usize..40).prop_map(|(at, n)| Edit::Delete(at, n)),
        (any::<usize>(), "[ -~\\n\\t\u{feff}°²]{1,12}").prop_map(|(at, s)| Edit::Insert(at, s)),
        (any::<usize>(), 0..NUMBERS.len()).prop_map(|(at, k)| Edit::Number(at, k)),
    ]
}

fn boundary(text: &str, at: usize) -> usize {
    let mut at = at % (text.len() + 1);
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut text = text.to_string();
    for e in edits {
        match e {
            Edit::Delete(at, n) => {
                let a = boundary(&text, *at);
                let b = boundary(&text, a + n);
                text.replace_range(a..b.max(a), "");
            }
            Edit::Insert(at, s) => {
                let a = boundary(&text, *at);
                text.insert_str(a, s);
            }
            Edit::Number(at, k) => {
                // The next number at or after `at`.
                let a = boundary(&text, *at);
                let Some(start) = text[a..].find(|c: char| c.is_ascii_digit()).map(|i| a + i)
                else {
                    continue;
                };
                let end = text[start..]
                    .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e'))
                    .map_or(text.len(), |i| start + i);
                text.replace_range(start..end, NUMBERS[*k]);
            }
        }
    }
    text
}

fn read(relative: &str) -> String {
    std::fs::read_to_string(common::repo_path(relative)).unwrap()
}

/// A scenario that parses is safe to estimate and to check.
fn exercise_scenario(s: &Scenario) {
    let options = twin::study::Options::default();
    let cost = twin::study::cost::estimate(s, s.profile.duration_s, options);
    let _ = cost.check("fuzz");
}

/// A flight that parses is safe to interpolate and to window.
fn exercise_flight(f: &Flight) {
    let (first, last) = (f.time_s[0], f.time_s[f.time_s.len() - 1]);
    for t in [first - 1.0, first, 0.5 * (first + last), last, last + 1.0] {
        let _ = f.at(t);
    }
    let _ = f.check_window(first, last, false);
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn the_scenario_parser_never_panics_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(s) = Scenario::parse(&text, &common::repo_path("scenarios/fuzz.toml")) {
            exercise_scenario(&s);
        }
    }

    #[test]
    fn the_scenario_parser_never_panics_on_a_mutated_scenario(edits in proptest::collection::vec(edit(), 1..6)) {
        for file in ["scenarios/mixed6.toml", "scenarios/rehearse.toml"] {
            let text = apply(&read(file), &edits);
            if let Ok(s) = Scenario::parse(&text, &common::repo_path(file)) {
                exercise_scenario(&s);
            }
        }
    }

    #[test]
    fn the_urdf_reader_never_panics_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = RigModel::from_urdf_str(&String::from_utf8_lossy(&bytes), "fuzz.urdf");
    }

    #[test]
    fn the_urdf_reader_never_panics_on_a_mutated_model(edits in proptest::collection::vec(edit(), 1..6)) {
        let text = apply(&read("models/sp100d.urdf"), &edits);
        let _ = RigModel::from_urdf_str(&text, "sp100d.urdf");
    }

    #[test]
    fn the_flight_reader_never_panics_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..600), axis in 0usize..6) {
        let axis: RocketAxis = ["x", "y", "z", "-x", "-y", "-z"][axis].parse().unwrap();
        if let Ok(f) = Flight::parse(&String::from_utf8_lossy(&bytes), "fuzz.csv", axis) {
            exercise_flight(&f);
        }
    }

    #[test]
    fn the_flight_reader_never_panics_on_a_mutated_flight(edits in proptest::collection::vec(edit(), 1..6)) {
        for (file, axis) in [
            ("tests/fixtures/flights/openrocket_semicolon_percent.csv", "x"),
            ("tests/fixtures/flights/flight_computer_imu.csv", "z"),
        ] {
            // The head of the file: its header, events and enough rows to read.
            let text: String = read(file).lines().take(60).collect::<Vec<_>>().join("\n");
            let text = apply(&text, &edits);
            if let Ok(f) = Flight::parse(&text, file, axis.parse().unwrap()) {
                exercise_flight(&f);
            }
        }
    }

    #[test]
    fn the_record_readers_never_panic_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = twin::record::parse_csv(&text, "fuzz.csv", Some(500.0));
        let _ = twin::record::lvm::parse(&text, "fuzz.lvm");
    }

    #[test]
    fn the_record_readers_never_panic_on_a_mutated_record(edits in proptest::collection::vec(edit(), 1..6)) {
        for file in [
            "tests/fixtures/records/mixed6_500hz.csv",
            "tests/fixtures/records/mixed6_500hz.lvm",
            "tests/fixtures/records/mixed6_500hz_nox_comma.lvm",
        ] {
            let text: String = read(file).lines().take(60).collect::<Vec<_>>().join("\n");
            let text = apply(&text, &edits);
            let table = if file.ends_with(".lvm") {
                twin::record::lvm::parse(&text, file)
            } else {
                twin::record::parse_csv(&text, file, None)
            };
            if let Ok(t) = table {
                prop_assert!(t.interval_s > 0.0 && t.channels.iter().all(|c| c.1.len() == t.len()));
            }
        }
    }
}
