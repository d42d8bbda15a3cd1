//! No panic on any input (issue #15): the scenario, URDF (with twin's extension),
//! flight and hardware-record parsers on arbitrary bytes and on mutations of the repository's own valid
//! files (bytes deleted, inserted, replaced; numbers swapped for extreme ones). Every
//! input must give a value or an error, never a panic; what parses must also survive
//! what runs next without running physics (the cost estimate, the flight's window check
//! and interpolation).
//!
//! The bytes go through the readers as the CLI calls them, from a file: the flight
//! loader's UTF-8 or Windows-1252 decoding and its byte-order mark, the record reader's
//! CSV and LVM decoding, and the TDMS reader on byte edits of a real file (a hang there
//! aborts the binary, keeping its input).
//!
//! CI runs [`CI_CASES`] cases per property from the fixed seed [`SEED`], so a failure in
//! CI is the same failure on a developer's machine; every failure's seed is kept in
//! `tests/fuzz_parsers.proptest-regressions` (commit it) and replayed first on every later
//! run. A long local run explores with a seed of its own:
//! `PROPTEST_RNG_SEED=7 PROPTEST_CASES=20000 cargo test --release --test fuzz_parsers`.

mod common;

use std::path::{Path, PathBuf};
use std::time::Duration;

use proptest::prelude::*;
use proptest::test_runner::{FileFailurePersistence, RngAlgorithm, RngSeed};
use twin::flight::{Flight, RocketAxis};
use twin::model::RigModel;
use twin::scenario::Scenario;

/// Cases per property in CI.
const CI_CASES: u32 = 48;

/// The seed every run starts from unless `PROPTEST_RNG_SEED` gives another.
const SEED: u64 = 2013;

fn config() -> ProptestConfig {
    let env = |key: &str| std::env::var(key).ok().and_then(|v| v.parse::<u64>().ok());
    ProptestConfig {
        cases: env("PROPTEST_CASES").map_or(CI_CASES, |c| c as u32),
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(env("PROPTEST_RNG_SEED").unwrap_or(SEED)),
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..ProptestConfig::default()
    }
}

/// `bytes` as the file `name` in a folder of this test thread's own.
fn file_with(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "twin-fuzz-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Bytes as a Windows tool writes them: any byte, the high half of Windows-1252 often
/// (`°`, `²`, `µ` are single bytes there), sometimes a UTF-8 byte-order mark in front.
fn windows_bytes() -> impl Strategy<Value = Vec<u8>> {
    (
        any::<bool>(),
        proptest::collection::vec(prop_oneof![3 => any::<u8>(), 1 => 0x80u8..=0xFF], 0..600),
    )
        .prop_map(|(bom, mut bytes)| {
            if bom {
                bytes.splice(0..0, [0xEF, 0xBB, 0xBF]);
            }
            bytes
        })
}

fn axis_of(k: usize) -> RocketAxis {
    ["x", "y", "z", "-x", "-y", "-z"][k].parse().unwrap()
}

/// A byte edit of a binary file: one byte, a truncation, or a length or offset field
/// overwritten with an extreme value (a u32 anywhere in the first 2 kB, where a TDMS
/// file's metadata is; a u64 at the lead-in's next-segment and raw-data offsets).
#[derive(Clone, Debug)]
enum ByteEdit {
    Set(usize, u8),
    Truncate(usize),
    U32(usize, u64),
    U64(usize, u64),
}

fn extreme() -> impl Strategy<Value = u64> {
    prop_oneof![
        Just(0u64),
        Just(u64::MAX),
        Just(u64::MAX - 27),
        Just(1u64 << 32),
        Just(59_234u64),
        any::<u64>(),
    ]
}

fn byte_edit() -> impl Strategy<Value = ByteEdit> {
    prop_oneof![
        (0usize..2048, any::<u8>()).prop_map(|(at, b)| ByteEdit::Set(at, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(at, b)| ByteEdit::Set(at, b)),
        any::<usize>().prop_map(ByteEdit::Truncate),
        (0usize..2048, extreme()).prop_map(|(at, v)| ByteEdit::U32(at, v)),
        (prop_oneof![Just(12usize), Just(20usize)], extreme())
            .prop_map(|(at, v)| ByteEdit::U64(at, v)),
    ]
}

fn apply_bytes(mut b: Vec<u8>, edits: &[ByteEdit]) -> Vec<u8> {
    fn put(b: &mut [u8], at: usize, v: &[u8]) {
        if let Some(s) = b.get_mut(at..at + v.len()) {
            s.copy_from_slice(v);
        }
    }
    for e in edits {
        match *e {
            ByteEdit::Set(at, v) if !b.is_empty() => {
                let n = b.len();
                b[at % n] = v;
            }
            ByteEdit::Set(..) => {}
            ByteEdit::Truncate(at) => b.truncate(at % (b.len() + 1)),
            ByteEdit::U32(at, v) => put(&mut b, at, &(v as u32).to_le_bytes()),
            ByteEdit::U64(at, v) => put(&mut b, at, &v.to_le_bytes()),
        }
    }
    b
}

/// How long a read of a 60 kB record may take before it counts as hung (s).
const HANG_S: u64 = 10;

/// `twin::record::read(path)` on a thread of its own. A read still running after
/// [`HANG_S`] keeps its input as `target/fuzz-hang.tdms` and aborts the test binary (a
/// hung thread cannot be stopped, and shrinking would start one more per attempt). A
/// panic in the read is the property's failure, as if it had been called here.
fn read_or_abort(path: &Path) -> Option<twin::record::Table> {
    let (tx, rx) = std::sync::mpsc::channel();
    let p = path.to_path_buf();
    let reader = std::thread::spawn(move || {
        let _ = tx.send(twin::record::read(&p, None, None).ok().map(|(_, t)| t));
    });
    match rx.recv_timeout(Duration::from_secs(HANG_S)) {
        Ok(table) => table,
        Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => match reader.join() {
            Err(panic) => std::panic::resume_unwind(panic),
            Ok(()) => unreachable!("the reader sent nothing and did not panic"),
        },
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
            let keep = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/fuzz-hang.tdms");
            let _ = std::fs::copy(path, &keep);
            eprintln!(
                "the record reader hung for {HANG_S} s on {}; kept as {}",
                path.display(),
                keep.display()
            );
            std::process::abort();
        }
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
    let cost = twin::study::cost::estimate(&common::sp100d(), s, s.profile.duration_s, options);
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

    /// The flight loader's own decoding: UTF-8, else Windows-1252, a BOM or not.
    #[test]
    fn the_flight_loader_never_panics_on_windows_bytes(bytes in windows_bytes(), axis in 0usize..6) {
        let path = file_with("fuzz.csv", &bytes);
        if let Ok(f) = Flight::load(&path, axis_of(axis)) {
            exercise_flight(&f);
        }
    }

    /// A mutated OpenRocket export saved as Windows-1252 (as OpenRocket up to 15.03 did
    /// on Windows) reads as its text does.
    #[test]
    fn a_windows_1252_flight_reads_as_its_text(edits in proptest::collection::vec(edit(), 1..6)) {
        let file = "tests/fixtures/flights/openrocket_semicolon_percent.csv";
        let text: String = read(file).lines().take(60).collect::<Vec<_>>().join("\n");
        let text = apply(&text, &edits);
        let (bytes, _, unmappable) = encoding_rs::WINDOWS_1252.encode(&text);
        let path = file_with("fuzz_1252.csv", &bytes);
        let loaded = Flight::load(&path, axis_of(0));
        if let Ok(f) = &loaded {
            exercise_flight(f);
        }
        // Text that is plain ASCII is UTF-8 too, and reads the same either way.
        if !unmappable && !text.is_ascii() {
            let parsed = Flight::parse(&text, &path.display().to_string(), axis_of(0));
            prop_assert_eq!(format!("{:?}", loaded.map(|f| f.time_s)), format!("{:?}", parsed.map(|f| f.time_s)));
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

    /// The record reader on bytes, as `twin compare` reads them (UTF-8 or not, a BOM).
    #[test]
    fn the_record_reader_never_panics_on_windows_bytes(bytes in windows_bytes()) {
        for name in ["fuzz.csv", "fuzz.lvm"] {
            let path = file_with(name, &bytes);
            let _ = twin::record::read(&path, Some(500.0), None);
            let _ = twin::record::read(&path, None, None);
        }
    }

    /// The TDMS reader on byte edits of a real file: a table or an error, in time, never
    /// a panic or a hang.
    #[test]
    fn the_tdms_reader_never_panics_or_hangs_on_an_edited_file(edits in proptest::collection::vec(byte_edit(), 1..4)) {
        let bytes = std::fs::read(common::repo_path("tests/fixtures/records/mixed6_500hz.tdms")).unwrap();
        let path = file_with("fuzz.tdms", &apply_bytes(bytes, &edits));
        if let Some(t) = read_or_abort(&path) {
            prop_assert!(t.interval_s > 0.0 && t.channels.iter().all(|c| c.1.len() == t.len()));
        }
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
