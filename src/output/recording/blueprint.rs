//! The viewer's layout of a recording: the rig's 3-D view, the series views per axis,
//! the joint tabs and the report beside them, for a study and for a rehearsal.

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Grid, Horizontal, SelectionPanel, Spatial3DView,
    Tabs, TextDocumentView, TextLogView, TimePanel, TimeSeriesView, Vertical,
};

use super::log::SIM_TIME;
use crate::model::RigModel;
use crate::study::AXES;

pub(super) fn grid(name: &str, views: Vec<ContainerLike>) -> ContainerLike {
    ContainerLike::from(Grid::new(views).with_grid_columns(2).with_name(name))
}

pub(super) fn series_view(name: impl Into<String>, origin: impl Into<String>) -> ContainerLike {
    ContainerLike::from(TimeSeriesView::new(name.into()).with_origin(origin.into()))
}

pub(super) fn rig_view() -> ContainerLike {
    ContainerLike::from(
        Spatial3DView::new("rig (simulated) and command (ghost)")
            .with_origin("/")
            .with_contents(["+ /rig/**"]),
    )
}

/// The joints' set-points and encoders, then the efforts with the loop's closure.
pub(super) fn joint_tabs(model: &RigModel) -> [ContainerLike; 2] {
    let joints = model
        .legs
        .iter()
        .flat_map(|l| [&l.prismatic.joint, &l.active.joint])
        .map(|j| series_view(j.clone(), format!("/joints/{j}")))
        .collect();
    [
        grid("joints", joints),
        ContainerLike::from(
            Vertical::new([
                series_view("actuator efforts", "/efforts"),
                series_view("loop-closure gap", "/fidelity"),
            ])
            .with_name("efforts and closures"),
        ),
    ]
}

/// The panels around the layout: all collapsed but the time panel's timeline.
pub(super) fn framed(root: impl Into<ContainerLike>) -> Blueprint {
    Blueprint::new(root)
        .with_auto_views(false)
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
        .with_time_panel(
            TimePanel::new()
                .with_timeline(SIM_TIME)
                .with_state(PanelState::Collapsed),
        )
}

/// The layout a study's recording opens with: the rig and the report on the left; on
/// the right, tabs of the sensor against the thesis, the joints, the budget, and
/// efforts with the loop's closure.
pub(super) fn blueprint(model: &RigModel) -> Blueprint {
    let imu = AXES
        .iter()
        .map(|a| {
            series_view(
                format!("{a}: thesis, recorded, physics"),
                format!("/imu/{a}"),
            )
        })
        .collect();
    let budget = AXES
        .iter()
        .map(|a| series_view(format!("{a}: error budget"), format!("/budget/{a}")))
        .collect();
    let [joints, efforts] = joint_tabs(model);
    let left = Vertical::new([
        rig_view(),
        ContainerLike::from(TextDocumentView::new("report").with_origin("/report")),
    ])
    .with_row_shares([3.0, 2.0]);
    let right = Tabs::new([
        grid("sensor vs thesis", imu),
        joints,
        grid("error budget", budget),
        efforts,
    ]);
    framed(
        Horizontal::new([ContainerLike::from(left), ContainerLike::from(right)])
            .with_column_shares([1.0, 1.4]),
    )
}

/// The layout a rehearsal's recording opens with: the rig, the verdict and the
/// timeline of events and bounds on the left; on the right, per sensor axis the flight
/// above the cue at the sensor and the record (each on its own scale), the bounds over
/// time, the report, the joints, and efforts with the loop's closure.
pub(super) fn rehearsal_blueprint(model: &RigModel) -> Blueprint {
    let axes: Vec<ContainerLike> = AXES
        .iter()
        .map(|a| {
            ContainerLike::from(
                Vertical::new([
                    series_view(format!("{a}: in flight"), format!("/rehearsal/{a}/flight")),
                    ContainerLike::from(
                        TimeSeriesView::new(format!("{a}: the cue at the sensor and the record"))
                            .with_origin(format!("/rehearsal/{a}"))
                            .with_contents([
                                format!("+ /rehearsal/{a}/cue"),
                                format!("+ /rehearsal/{a}/recorded"),
                            ]),
                    ),
                ])
                .with_name(*a),
            )
        })
        .collect();
    let [joints, efforts] = joint_tabs(model);
    let left = Vertical::new([
        rig_view(),
        ContainerLike::from(TextDocumentView::new("verdict").with_origin("/verdict")),
        ContainerLike::from(TextLogView::new("events and bounds").with_origin("/events")),
    ])
    .with_row_shares([3.0, 1.5, 1.5]);
    let right = Tabs::new([
        ContainerLike::from(
            Grid::new(axes)
                .with_grid_columns(3)
                .with_name("flight and rig"),
        ),
        series_view("bounds active (1: holding the cue)", "/bounds"),
        ContainerLike::from(TextDocumentView::new("report").with_origin("/report")),
        joints,
        efforts,
    ]);
    framed(
        Horizontal::new([ContainerLike::from(left), ContainerLike::from(right)])
            .with_column_shares([1.0, 1.6]),
    )
}
