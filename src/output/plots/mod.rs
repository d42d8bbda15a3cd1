//! Figures like the thesis's, as PNG files drawn with `plotters`: `twin scenario
//! --plots` writes Fig. 6.2(a)–(f) for a study (expected, recorded, full physics per
//! sensor axis) or, for the single-axis tests, Fig. 6.1(a)–(f) and the encoder figures
//! 6.1(g)–(i); `twin regress --plots DIR` writes the chapter-2 and chapter-3 figures.
//! Axes are in the thesis's units (mm, mm/s², °, °/s) and every figure has a legend.
//!
//! The text is set in DejaVu Sans, embedded from `assets/fonts/` (no system font lookup).
//!
//! This file declares the room's files and re-exports them. The figure model (a
//! [`Figure`] of [`Panel`]s with their [`Series`], [`Mark`]s and [`Span`]s) is
//! `figure.rs`; `draw.rs` draws it (panels, marks, spans, bars, axes and the
//! font); each command's figures are a file of their own: `study.rs` (`twin scenario`),
//! `compare.rs` (`twin compare`), `regress.rs` (`twin regress`), `rehearse.rs` (`twin
//! rehearse`), `sweep.rs` (`twin sweep`) and `iterate.rs` (`twin iterate`).

mod compare;
mod draw;
mod figure;
mod iterate;
mod regress;
mod rehearse;
mod study;
mod sweep;

pub use compare::compare_figures;
pub use draw::{render, render_all};
pub use figure::*;
pub use iterate::iteration_figures;
pub use regress::{chapter2_figures, chapter3_figures};
pub use rehearse::rehearsal_figures;
pub use study::study_figures;
pub use sweep::sweep_figures;
