//! A hardware test record (`twin compare RECORD`): what the thesis's chain recorded on
//! the real rig (DIGEST §6: the AR10's six outputs on an NI PXIe-6363 under LabVIEW),
//! read from the files LabVIEW writes and mapped onto the sensor's axes.
//!
//! Three formats, by extension:
//! - CSV (`.csv`, `.txt`): a header row of channel names, `,`, `;` or tab separated, a
//!   time column (a name starting `time` or `t`, in s or ms by its unit) or, without
//!   one, the map's declared `sample_rate_hz`;
//! - LabVIEW Measurement File (`.lvm`, text; [`lvm`]): the `LabVIEW Measurement` header
//!   and each segment's header up to `***End_of_Header***`, `Delta_X` for the sample
//!   interval, `X_Columns` `One`, `Multi` or `No`, the separator and
//!   `Decimal_Separator` honoured;
//! - TDMS (`.tdms`, NI's binary format; [`tdms`], through the `tdms` crate): the
//!   channels of one group, double or single floats, timed by their `wf_increment` and
//!   `wf_start_offset`.
//!
//! A record is refused, naming the file, the channel and the sample or line, when a
//! time is not increasing or not uniform, a value is not a number, a channel the map
//! names is missing, or a rate the map declares contradicts the file's.
//!
//! The channel map ([`CaptureToml`], `[capture]` in the scenario or a file of its own)
//! says which channel is which sensor axis and with which sign, and whether it holds
//! volts (converted with the sensor preset's zero and sensitivity, by the caller) or
//! physical units.
//!
//! This file declares the room's files and re-exports them: the table every reader
//! gives (`table.rs`), the readers (`csv.rs`, [`lvm`], [`tdms`]) and the dispatch by
//! format (`read.rs`), and the `[capture]` channel map with the sensor channels it
//! reads (`capture.rs`).

mod capture;
mod csv;
pub mod lvm;
mod read;
mod table;
pub mod tdms;

pub use capture::*;
pub use csv::parse_csv;
pub use read::read;
pub use table::*;
