//! A regression's row: the thesis's value beside the twin's, with its [`Verdict`].

use serde::Serialize;

/// How a row came out.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Matches within the thesis's rounding.
    Pass,
    /// Disagrees for the stated physical reason.
    DocumentedDeviation,
    /// Disagrees.
    Fail,
}

/// One row of the regression table.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// Thesis figure, e.g. "Fig. 2.5(b)".
    pub figure: String,
    /// What is compared, with its unit.
    pub quantity: String,
    /// The thesis's value as printed.
    pub thesis: String,
    /// The twin's value.
    pub twin: String,
    /// twin − thesis, or a description.
    pub deviation: String,
    /// Pass, documented deviation or fail.
    pub verdict: Verdict,
    /// Why, for a deviation or a failure.
    pub reason: String,
}

/// Whether every row passed or is a documented deviation.
pub fn all_pass(rows: &[Row]) -> bool {
    rows.iter().all(|r| r.verdict != Verdict::Fail)
}
