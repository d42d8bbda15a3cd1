//! What a run leaves behind: the files `twin scenario` and `twin rehearse` write
//! ([`report`]), figures like the thesis's ([`plots`]) and rerun recordings
//! ([`recording`]), a sweep's table ([`table`]), each run in a folder of its own
//! ([`run_dir`]).

pub mod plots;
pub mod recording;
pub mod report;
pub mod run_dir;
pub mod table;

/// The thesis's units for a sensor axis ([`crate::study::AXES`] order): mm/s² for
/// accelerations, °/s for rates, and the factor from SI.
pub fn thesis_unit(axis: usize) -> (f64, &'static str) {
    if axis < 3 {
        (1e3, "mm/s²")
    } else {
        (1f64.to_degrees(), "°/s")
    }
}
