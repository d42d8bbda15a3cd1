//! What a run leaves behind: the files `twin scenario` and `twin rehearse` write
//! ([`report`]), figures like the thesis's ([`plots`]) and rerun recordings
//! ([`recording`]), each run in a folder of its own ([`run_dir`]).

pub mod plots;
pub mod recording;
pub mod report;
pub mod run_dir;
