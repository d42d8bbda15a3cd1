//! The error budget computed: the run's variants (each [`Source`] removed in turn), what
//! each contributes to the record's error, and the references it is measured against
//! (the thesis's eqs. 6.1/6.2 as compared, or the corrected expectation). Reads the
//! records of the run's variants; gives a [`Budget`] per reference.

use nalgebra::Vector3;

use super::analysis::rms;
use super::daq::channels;
use super::expectation::filtered_expectation;
use super::results::{Budget, Row, Source};
use crate::pipeline::profile::Trajectory;
use crate::scenario::Scenario;
use crate::sensor::imu::{ImuSample, ImuSpec};

/// The sensor with the sensor-side sources in `removed` taken out.
pub(super) fn sensor_without(spec: &ImuSpec, removed: &[Source]) -> ImuSpec {
    let mut s = spec.clone();
    for source in removed {
        s = match source {
            Source::LeverArm => s.at_plate_origin(),
            Source::SensorFilter => s.without_filter(),
            Source::Noise => s.without_noise(),
            Source::ScaleAlignment => s.without_scale_alignment(),
            _ => s,
        };
    }
    s
}

/// The runs of the budget: the full run, the noiseless sensor, the noiseless sensor with
/// each other source removed, and every source removed. Noise is the one random
/// source: its contribution is the full record minus the noiseless one, and every other
/// source is removed from the noiseless sensor, so that removing the filter, say, does
/// not also widen the noise's band. A rig without joint `friction` has none to remove:
/// that variant is the noiseless one, and is not run. A rig with it also runs the servos
/// on the every-sample card frictionless, what the perfect servo is compared with (the
/// perfect servo has no friction either, and the friction is its own source).
pub(super) fn budget_variants(friction: bool) -> Vec<Vec<Source>> {
    let mut variants = vec![Vec::new(), vec![Source::Noise]];
    variants.extend(
        Source::ALL
            .into_iter()
            .filter(|&s| s != Source::Noise && (friction || s != Source::JointFriction))
            .map(|s| vec![Source::Noise, s]),
    );
    if friction {
        variants.push(SERVOS_FRICTIONLESS.to_vec());
    }
    variants.push(Source::ALL.to_vec());
    variants
}

/// The servos on the every-sample card with frictionless joints.
const SERVOS_FRICTIONLESS: [Source; 3] = [
    Source::Noise,
    Source::ContourInterpolation,
    Source::JointFriction,
];

/// What a budget compares the record with, per row and axis: the reference the record
/// should read, and the reference with a source taken out of it.
pub(super) struct Reference {
    /// The full reference.
    pub(super) full: Vec<[f64; 6]>,
    /// The reference without each source it models.
    pub(super) without: Vec<(Source, Vec<[f64; 6]>)>,
    /// The reference without every source it models.
    pub(super) all_removed: Vec<[f64; 6]>,
}

impl Reference {
    /// The sources the corrected expectation models.
    const EXPECTED: [Source; 3] = [
        Source::GravityProjection,
        Source::LeverArm,
        Source::SensorFilter,
    ];

    /// Eqs. 6.1 and 6.2 as the thesis compares them, plus the static reading
    /// `minus_g` it removes: a reference that models no source.
    pub(super) fn thesis(rows: &[Row], minus_g: &dyn Fn(usize) -> f64) -> Self {
        let full: Vec<[f64; 6]> = rows
            .iter()
            .map(|r| std::array::from_fn(|c| r.thesis[c] + minus_g(c)))
            .collect();
        Self {
            all_removed: full.clone(),
            full,
            without: Vec::new(),
        }
    }

    /// The corrected expectation ([`filtered_expectation`]) at the times of `rows`, with
    /// and without each source it models; `static_g` is the reading of gravity at rest.
    pub(super) fn expected(
        spec: &ImuSpec,
        trajectory: &Trajectory,
        scenario: &Scenario,
        static_g: &Vector3<f64>,
        rows: &[Row],
    ) -> Self {
        let times: Vec<f64> = rows.iter().map(|r| r.time_s).collect();
        let gravity = Vector3::new(0.0, 0.0, scenario.simulation.gravity_m_s2);
        let expectation = |removed: &[Source]| {
            let fixed = removed
                .contains(&Source::GravityProjection)
                .then_some(static_g);
            filtered_expectation(
                &sensor_without(spec, removed),
                trajectory,
                scenario.profile.duration_s,
                &gravity,
                fixed,
                &times,
            )
        };
        Self {
            full: expectation(&[]),
            without: Self::EXPECTED
                .iter()
                .map(|&s| (s, expectation(&[s])))
                .collect(),
            all_removed: expectation(&Self::EXPECTED),
        }
    }

    /// How the reference changes at row `k`, axis `c`, when `source` is taken out.
    pub(super) fn change(&self, source: Source, k: usize, c: usize) -> f64 {
        self.without
            .iter()
            .find(|(s, _)| *s == source)
            .map_or(0.0, |(_, v)| self.full[k][c] - v[k][c])
    }
}

/// The budget from the records of [`budget_variants`] (`variants[0]` is the full run)
/// against `reference`: a source's contribution is the change of the record between
/// the variant without it and the variant that differs from that by the source alone,
/// less the change of the reference without that source. A source whose variant was not
/// run (friction on a rig without it) contributes nothing.
pub(super) fn error_budget(
    variants: &[Vec<Source>],
    records: &[Vec<ImuSample>],
    reference: &Reference,
) -> Budget {
    let run = |v: &[Source]| variants.iter().position(|x| x.as_slice() == v);
    let find = |v: &[Source]| run(v).expect("a budget variant");
    let noiseless = find(&[Source::Noise]);
    let pairs: Vec<(Source, usize, usize)> = Source::ALL
        .into_iter()
        .map(|s| {
            let (with, without) = match s {
                Source::Noise => (0, noiseless),
                // The perfect servo has a point at every sample: compare it with the
                // servos given the same card (and, on a rig with friction, none).
                Source::ServoTracking => (
                    run(&SERVOS_FRICTIONLESS)
                        .unwrap_or_else(|| find(&[Source::Noise, Source::ContourInterpolation])),
                    find(&[Source::Noise, s]),
                ),
                _ => (noiseless, run(&[Source::Noise, s]).unwrap_or(noiseless)),
            };
            (s, with, without)
        })
        .collect();
    let all = find(&Source::ALL);
    let scale = find(&[Source::Noise, Source::ScaleAlignment]);
    let rows = reference.full.len();
    let value = |r: usize, k: usize, c: usize| channels(&records[r][k])[c];
    let per_axis = |f: &dyn Fn(usize, usize) -> f64| -> [f64; 6] {
        std::array::from_fn(|c| rms((0..rows).map(|k| f(k, c))))
    };
    let change = |(s, with, without): (Source, usize, usize), k: usize, c: usize| {
        value(with, k, c) - value(without, k, c) - reference.change(s, k, c)
    };
    let explained_at = |k: usize, c: usize| -> f64 { pairs.iter().map(|&p| change(p, k, c)).sum() };
    let error = |k: usize, c: usize| value(0, k, c) - reference.full[k][c];
    Budget {
        contributions: pairs
            .iter()
            .map(|&p| per_axis(&|k, c| change(p, k, c)))
            .collect(),
        total: per_axis(&error),
        explained: per_axis(&explained_at),
        remainder: per_axis(&|k, c| error(k, c) - explained_at(k, c)),
        all_removed: per_axis(&|k, c| value(all, k, c) - reference.all_removed[k][c]),
        sensor_own: per_axis(&|k, c| value(0, k, c) - value(scale, k, c)),
    }
}
