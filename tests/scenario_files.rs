//! Scenario files (schema 1): the shipped scenarios load, and every error names the
//! file, the key (with toml's line), the bad value and what was expected; unknown keys
//! are errors with a suggestion when one is close.

mod common;

use twin::pipeline::card::Interpolation;
use twin::scenario::Scenario;

const MINIMAL: &str = "schema = 1\nname = \"m\"\n[profile]\nduration_s = 1.0\n";

fn refuse(text: &str) -> String {
    Scenario::parse(text, "bad.toml")
        .map(|_| ())
        .unwrap_err()
        .to_string()
}

#[test]
fn shipped_scenarios_load() {
    let dir = common::repo_path("scenarios");
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue; // scenarios/sweeps/
        }
        let s = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            (s.controller.actual_interval_s - 10.12e-3).abs() < 1e-15,
            "{}: the thesis's measured interval",
            path.display()
        );
        names.push(s.name);
    }
    names.sort();
    assert_eq!(
        names,
        [
            "fig6_1a_px",
            "fig6_1a_px_corrected",
            "fig6_1b_py",
            "fig6_1c_pz",
            "fig6_1d_roll",
            "fig6_1e_pitch",
            "fig6_1f_yaw",
            "mixed6",
            "mixed6_corrected",
            "mixed6_identify",
            "rehearse"
        ]
    );
}

#[test]
fn defaults_are_documented_values() {
    let s = Scenario::parse(MINIMAL, "m.toml").unwrap();
    assert_eq!(s.profile.sample_interval_s, 1e-3);
    assert_eq!(s.controller.contour_interval_s, 10e-3);
    assert_eq!(
        s.controller.actual_interval_s, 10e-3,
        "actual defaults to the commanded interval"
    );
    assert_eq!(s.controller.interpolation, Interpolation::Cubic);
    assert!(
        s.profile
            .accel
            .iter()
            .chain(&s.profile.rate)
            .all(|c| c.is_zero())
    );
}

#[test]
fn an_unknown_key_is_refused_with_a_suggestion() {
    let err = refuse(&MINIMAL.replace("[profile]\n", "[profile]\nsample_intervall_ms = 2\n"));
    assert!(
        err.starts_with("bad.toml: ") && err.contains("line 4"),
        "{err}"
    );
    assert!(
        err.contains("unknown field `sample_intervall_ms`")
            && err.contains("did you mean `sample_interval_ms`?"),
        "{err}"
    );
}

#[test]
fn a_wrong_type_names_the_line() {
    let err = refuse(&MINIMAL.replace("duration_s = 1.0", "duration_s = \"ten\""));
    assert!(
        err.contains("line 4") && err.contains("duration_s"),
        "{err}"
    );
}

#[test]
fn bad_values_name_key_value_and_expectation() {
    let cases = [
        (
            MINIMAL.replace("schema = 1", "schema = 2"),
            "bad.toml: schema = 2: expected 1",
        ),
        (
            MINIMAL.replace("1.0", "-1.0"),
            "bad.toml: profile.duration_s = -1: expected a finite number > 0",
        ),
        (
            MINIMAL.replace("1.0", "1.0005"),
            "bad.toml: profile.duration_s = 1.0005: expected a whole number of sample intervals",
        ),
        (
            format!("{MINIMAL}[profile.accel_mm_s2]\nx = \"1000*cos(10*s)\"\n"),
            "bad.toml: profile.accel_mm_s2.x = \"1000*cos(10*s)\": expected an expression in t alone",
        ),
        (
            MINIMAL.replace("1.0", "1.005"),
            "bad.toml: profile.duration_s = 1.005: expected a whole number of controller.contour_interval_ms = 10",
        ),
        (
            format!("{MINIMAL}[profile.rate_deg_s]\nyaw = \"20*sin(10*t\"\n"),
            "bad.toml: profile.rate_deg_s.yaw = \"20*sin(10*t\": expected an expression in t",
        ),
        (
            format!("{MINIMAL}[controller]\ncontour_interval_ms = 2.5\n"),
            "bad.toml: controller.contour_interval_ms = 2.5: expected a whole multiple of profile.sample_interval_ms = 1",
        ),
        (
            format!("{MINIMAL}[profile.initial]\nposition_mm = [0, nan, 0]\n"),
            "bad.toml: profile.initial.position_mm = [0.0, NaN, 0.0]: expected three finite numbers",
        ),
    ];
    for (text, want) in cases {
        let err = refuse(&text);
        assert!(err.starts_with(want), "got  {err}\nwant {want}");
    }
}

#[test]
fn an_unreadable_file_is_named() {
    let err = Scenario::load("scenarios/none.toml")
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("scenarios/none.toml: cannot read"), "{err}");
}

/// `[sensor]` takes the preset's own tables to replace some of its values for one
/// scenario; a key the preset lacks is refused with the keys it could be, and an
/// overridden value is checked as the preset's own.
#[test]
fn sensor_preset_values_can_be_overridden() {
    let base = "schema = 1\nname = \"s\"\n[profile]\nduration_s = 1.0\n[sensor]\npreset = \"../assets/sensors/ar10.toml\"\n";
    // Named as if in scenarios/, so that the preset path resolves.
    let path = common::repo_path("scenarios/override.toml");
    let plain = Scenario::parse(base, &path).unwrap().sensor.unwrap();
    let quiet = Scenario::parse(
        &format!(
            "{base}[sensor.gyroscope]\nnoise_density_deg_s_rthz = 0.01\n[sensor.daq]\nbits = 12\n"
        ),
        &path,
    )
    .unwrap()
    .sensor
    .unwrap();
    assert_eq!(quiet.gyro.noise_density, 0.01f64.to_radians());
    assert_eq!(quiet.daq.bits, 12);
    assert_eq!(quiet.accel, plain.accel, "the rest is the preset's");
    let err = Scenario::parse(
        &format!("{base}[sensor.gyroscope]\nnoise_densty_deg_s_rthz = 0.01\n"),
        &path,
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("sensor.gyroscope.noise_densty_deg_s_rthz")
            && err.contains("expected one of noise_density_deg_s_rthz"),
        "{err}"
    );
    let err = Scenario::parse(
        &format!("{base}[sensor.accelerometer]\nbandwidth_hz = -50\n"),
        &path,
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("with the scenario's overrides")
            && err.contains("accelerometer.bandwidth_hz = -50"),
        "{err}"
    );
}

#[test]
fn expressions_take_numbers_as_users_type_them() {
    // Scientific notation is a number, not the variable `e3` (issue #15).
    let with = |x: &str| {
        let text = format!("{MINIMAL}[profile.accel_mm_s2]\nx = \"{x}\"\n");
        Scenario::parse(&text, "m.toml").unwrap_or_else(|e| panic!("{x}: {e}"))
    };
    for (written, plain) in [
        ("1e3*cos(10*t)", "1000*cos(10*t)"),
        ("2.5E-2*t", "0.025*t"),
        ("1e+2 - .5", "100 - 0.5"),
        ("3*E", "3*2.718281828459045"),
    ] {
        let (a, b) = (with(written), with(plain));
        for t in [0.0, 0.1, 0.37] {
            let (x, y) = (a.profile.accel[0].at(t), b.profile.accel[0].at(t));
            assert!(
                (x - y).abs() <= 1e-12 * y.abs().max(1.0),
                "{written}: {x} against {y} at {t} s"
            );
        }
    }
    // A misspelt exponent is still refused, naming the key.
    let err = refuse(&format!("{MINIMAL}[profile.accel_mm_s2]\nx = \"1e*t\"\n"));
    assert!(
        err.contains("profile.accel_mm_s2.x") && err.contains("1e*t"),
        "{err}"
    );
}

/// Inputs that ran silently (issue #15): an array longer than its key takes, a servo
/// without stiffness, a DAQ rate the physics step cannot deliver. Each is refused
/// naming the key, the value and what was expected.
#[test]
fn what_would_run_silently_wrong_is_refused() {
    let sensor = "[sensor]\npreset = \"../assets/sensors/ar10.toml\"\n";
    let path = common::repo_path("scenarios/silent.toml");
    let refuse_here = |text: String| {
        Scenario::parse(&text, &path)
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let err = refuse_here(format!("{MINIMAL}{sensor}position_mm = [80, 50, 30, 4]\n"));
    assert!(
        err.contains("line 7") && err.contains("invalid length 4, expected 3 numbers"),
        "{err}"
    );
    let err = refuse_here(format!(
        "{MINIMAL}[profile.initial]\nattitude_deg = [1, 2]\n"
    ));
    assert!(
        err.contains("invalid length 2, expected 3 numbers"),
        "{err}"
    );
    let err = refuse_here(format!("{MINIMAL}[cueing]\nwindow_s = [0.5, 3.0, 4.0]\n"));
    assert!(
        err.contains("invalid length 3, expected 2 numbers"),
        "{err}"
    );
    let err = refuse_here(format!(
        "{MINIMAL}[controller.servo]\nrevolute_kd_nm_s_rad = 0\n"
    ));
    assert!(
        err.ends_with("controller.servo.revolute_kd_nm_s_rad = 0: expected a finite number > 0"),
        "{err}"
    );
    let err = refuse_here(format!(
        "{MINIMAL}{sensor}[sensor.daq]\nsample_rate_hz = 300.0\n"
    ));
    assert!(
        err.ends_with(
            "sensor.daq.sample_rate_hz = 300: expected a rate that divides the physics rate, 1000 Hz (simulation.dt_ms = 1), so that the DAQ reads every k-th step"
        ),
        "{err}"
    );
    // A friction the joints cannot have.
    let err = refuse_here(format!(
        "{MINIMAL}[simulation]\njoint_friction_scale = -0.5\n"
    ));
    assert!(
        err.ends_with("simulation.joint_friction_scale = -0.5: expected a finite number ≥ 0"),
        "{err}"
    );
    let err = refuse_here(format!("{MINIMAL}[simulation]\njoint_damping_scale = -2\n"));
    assert!(
        err.ends_with("simulation.joint_damping_scale = -2: expected a finite number ≥ 0"),
        "{err}"
    );
    // A rate that divides it is fine.
    let ok = format!("{MINIMAL}{sensor}[sensor.daq]\nsample_rate_hz = 500.0\n");
    assert!(Scenario::parse(&ok, &path).is_ok());
}
