//! The sample flight (`assets/flights/sample_openrocket.csv`) is exactly what
//! `cargo run --release --example sample_flight` writes, so that anyone can regenerate
//! it from the cited model; and it reads as an OpenRocket export with its events.

#[allow(dead_code)]
#[path = "../examples/sample_flight.rs"]
mod sample_flight;

mod common;

#[test]
fn the_committed_sample_flight_is_what_the_example_writes() {
    let mut written = Vec::new();
    sample_flight::write_csv(&mut written, &sample_flight::simulate()).unwrap();
    let committed =
        std::fs::read_to_string(common::repo_path("assets/flights/sample_openrocket.csv")).unwrap();
    assert!(
        String::from_utf8(written).unwrap() == committed,
        "regenerate it with `cargo run --release --example sample_flight`"
    );
}

#[test]
fn the_sample_flight_reads_as_an_openrocket_export() {
    let f = twin::flight::Flight::load(
        common::repo_path("assets/flights/sample_openrocket.csv"),
        Default::default(),
    )
    .unwrap();
    assert_eq!(f.format, twin::flight::Format::OpenRocket);
    let names: Vec<&str> = f.events.iter().map(|(n, _)| n.as_str()).collect();
    for event in ["LAUNCH", "LIFTOFF", "BURNOUT", "APOGEE"] {
        assert!(names.contains(&event), "{names:?}");
    }
    // The boost: the IMU along the rocket's axis reads over 10 g.
    let peak = f
        .specific_force_m_s2
        .iter()
        .map(|v| v.x)
        .fold(0.0, f64::max);
    assert!(peak > 10.0 * twin::units::STANDARD_GRAVITY, "{peak}");
    // As the README states it: a 14.2 g peak along the axis, burnout at 2.5 s.
    let g = peak / twin::units::STANDARD_GRAVITY;
    assert!((g - 14.2).abs() <= 0.05, "{g} g");
    let burnout = f.events.iter().find(|(n, _)| n == "BURNOUT").unwrap().1;
    assert!((burnout - 2.5).abs() <= 0.05, "burnout at {burnout} s");
    // ...and its apogee of 2489 m, the file's own altitude column (twin reads no
    // altitude).
    let text =
        std::fs::read_to_string(common::repo_path("assets/flights/sample_openrocket.csv")).unwrap();
    let apogee = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| l.split(',').nth(1)?.parse::<f64>().ok())
        .fold(0.0, f64::max);
    assert!((apogee - 2489.0).abs() <= 0.5, "apogee {apogee} m");
}
