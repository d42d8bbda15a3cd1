//! `twin`: the command line of the SP-100D digital twin. See README.md. This file
//! parses the command line and dispatches; the commands are in `cli/`.

mod cli;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::{Args, Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "twin",
    version,
    about = "Digital twin of the SP-100D 3-RRPS IMU test rig"
)]
struct Cli {
    /// Rig model (URDF with twin's loop-closure extension).
    #[arg(long, global = true, default_value = "models/sp100d.urdf")]
    model: PathBuf,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inverse kinematics of one pose (eqs. 2.6, 2.7).
    Ik {
        /// Pose change from home: "PX,PY,PZ,ROLL,PITCH,YAW" in mm and degrees (PZ = 0 is home height).
        #[arg(long, allow_hyphen_values = true)]
        pose: String,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Forward kinematics (Newton–Raphson from home) of joint changes.
    Fk {
        /// Joint changes from home: "DL1,DL2,DL3,DTH1,DTH2,DTH3" in mm and degrees.
        #[arg(long, allow_hyphen_values = true)]
        joints: String,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Fit the rig's radial offset R − r and home height h to reference IK cases.
    Calibrate {
        /// Case table (TOML), e.g. assets/thesis/ik_cases.toml.
        cases: PathBuf,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Pre-flight check of a scenario without physics: every limit the profile would
    /// break, and integration drift; exits non-zero if a limit breaks.
    Check {
        /// Scenario file (TOML), e.g. scenarios/mixed6.toml.
        scenario: PathBuf,
    },
    /// Write the set-point table for the real motion card (refused if a limit breaks).
    Export {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output CSV file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Write what the sensor should read of the command on the DAQ's time base: specific
    /// force with gravity and the lever arm at the mounted sensor, body rates, the known
    /// bandwidth applied, in physical units and volts (instead of eq. 6.2).
    Expected {
        /// Scenario file (TOML) with a [sensor] table.
        scenario: PathBuf,
        /// Output CSV file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Compare a hardware record (CSV, LabVIEW .lvm or NI .tdms) with the twin's
    /// prediction of the scenario: aligned in time, per axis against the twin and
    /// against eqs. 6.1/6.2; writes DIR/compare.json and aligned.csv.
    Compare {
        /// The record file.
        record: PathBuf,
        /// The scenario the record is a run of (with a [sensor] table).
        #[arg(long)]
        scenario: PathBuf,
        /// A channel map (a TOML file with a [capture] table; default: the scenario's
        /// [capture], or channels named by axis).
        #[arg(long)]
        map: Option<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Also draw the record against the twin per axis (compare_<axis>.png).
        #[arg(long)]
        plots: bool,
        /// Also write a rerun recording (.rrd): per axis the record beside the twin
        /// before and after the fit, and the residual.
        #[arg(long, value_name = "FILE.rrd")]
        rrd: Option<PathBuf>,
    },
    /// Choose the servos' acceleration feed-forward gains (with --pd also their PD
    /// gains) that make the plate follow the card best on a scenario, within the
    /// actuators' limits; prints them with the tracking error before and after.
    Tune {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Also tune the PD gains.
        #[arg(long)]
        pd: bool,
    },
    /// Run a scenario on the physics twin (stages 1–4 and the simulated rig) and print
    /// its fidelity: closure gap, FK consistency, tracking, saturation.
    Sim {
        /// Scenario file (TOML).
        scenario: PathBuf,
    },
    /// Rehearse the sensor test: the pipeline on the physics twin with the virtual IMU,
    /// written to DIR (imu.csv, expected.csv, report.json) and summarised.
    Scenario {
        /// Scenario file (TOML) with a [sensor] table, e.g. scenarios/mixed6.toml.
        scenario: PathBuf,
        /// Output folder (default: the scenario's simulation.output_dir, runs/<name>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also draw the thesis-style figures (PNG) into the output folder.
        #[arg(long)]
        plots: bool,
        /// Also write a rerun recording (.rrd) of the run.
        #[arg(long, value_name = "FILE.rrd")]
        rrd: Option<PathBuf>,
        /// Open the recording in the rerun viewer (`rerun` on PATH); without --rrd the
        /// recording goes to DIR/recording.rrd.
        #[arg(long)]
        spawn: bool,
        /// Also run the full motion at a quarter of the physics step and report the
        /// engine's numerical error (fidelity.numerical_rms in report.json).
        #[arg(long)]
        convergence: bool,
        /// Lay this TOML over the scenario (repeatable): its keys replace the
        /// scenario's, such as the fitted.toml `twin compare` writes.
        #[arg(long, value_name = "FILE.toml")]
        overlay: Vec<PathBuf>,
    },
    /// Drive iteration: from a run's record (--record, the hardware's) the table that
    /// makes the next run play the profile, or the whole loop offline on a plant the
    /// model does not know (--simulate N --plant PLANT.toml); writes DIR's table.csv
    /// (as `twin export` writes it), drive.csv (the drive it was planned from, for
    /// --drive next time) and report.json.
    Iterate(cli::iterate::IterateArgs),
    /// Rehearse a rocket flight: cue it onto the rig (classical washout), play it on the
    /// physics twin with the virtual IMU, and say what the test can and cannot reproduce.
    Rehearse {
        /// Flight file: an OpenRocket CSV export, a RocketPy export or a plain CSV.
        flight: PathBuf,
        /// A plain CSV's axis along the rocket, toward the nose: x, y or z, signed
        /// (-z) for a sensor mounted the other way round; its pad reading must show 1 g
        /// on it.
        #[arg(long, default_value = "x", allow_hyphen_values = true)]
        rocket_axis: twin::flight::RocketAxis,
        /// With FLIGHT a simulated accelerometer's own file (RocketPy's
        /// `export_measured_data`: `t,ax,ay,az` CSV, or JSON), the gyroscope's file beside
        /// it: the two are read as one flight, --rocket-axis naming the sensor's axis
        /// along the rocket (RocketPy's is z).
        #[arg(long, value_name = "GYRO")]
        gyro: Option<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Base scenario: its controller, [sensor], [simulation] and [cueing] are used.
        #[arg(long, default_value = "scenarios/rehearse.toml")]
        scenario: PathBuf,
        /// Also draw the figures (PNG) into the output folder.
        #[arg(long)]
        plots: bool,
        /// Also write a rerun recording (.rrd), the flight's signal beside the rig's.
        #[arg(long, value_name = "FILE.rrd")]
        rrd: Option<PathBuf>,
        /// Lay this TOML over the base scenario (repeatable), such as the fitted.toml
        /// `twin compare` writes.
        #[arg(long, value_name = "FILE.toml")]
        overlay: Vec<PathBuf>,
    },
    /// Design the identification test of a scenario's rig: each channel at its own
    /// frequency, within the rig's limits, long enough that its record determines every
    /// parameter `twin compare` fits; writes DIR/identify.toml and says its bound.
    DesignTest {
        /// The scenario of the rig (with a [sensor] table).
        scenario: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Sweep the rig's uncertainties: a full study per run with parameters drawn from
    /// the sweep file's distributions or grid, in parallel, to DIR/results.parquet,
    /// summary.json and report.json; `twin sweep merge` joins shards.
    Sweep(SweepArgs),
    /// Run every thesis regression; exits non-zero if any check fails.
    Regress {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// The chapter-3 simulation model (Fig. 3.3(b)).
        #[arg(long, default_value = "models/thesis_ch3.urdf")]
        ch3_model: PathBuf,
        /// Where the Fig. 6.1 single-axis scenarios are.
        #[arg(long, default_value = "scenarios")]
        scenarios: PathBuf,
        /// Also draw the chapter-2 and chapter-3 figures (PNG) into DIR.
        #[arg(long, value_name = "DIR")]
        plots: Option<PathBuf>,
    },
}

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true)]
struct SweepArgs {
    #[command(subcommand)]
    merge: Option<SweepCommand>,
    /// Sweep file (TOML), e.g. scenarios/sweeps/mounting.toml.
    sweep: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run only shard K of N (a contiguous slice of the runs), e.g. for a cluster's
    /// array job: --shard $((SLURM_ARRAY_TASK_ID + 1))/$SLURM_ARRAY_TASK_COUNT.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Also draw the histograms and the sensitivity chart (PNG).
    #[arg(long)]
    plots: bool,
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Join the shards' folders into the table one machine would have written.
    Merge {
        /// The shards' output folders.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Also draw the figures.
        #[arg(long)]
        plots: bool,
    },
}

fn run(cli: Cli) -> Result<bool> {
    let model = cli::load_model(&cli.model)?;
    match cli.command {
        Command::Ik { pose, json } => cli::kinematics::ik(&model, &pose, json).map(|_| true),
        Command::Fk { joints, json } => cli::kinematics::fk(&model, &joints, json).map(|_| true),
        Command::Calibrate { cases, json } => {
            cli::kinematics::calibrate_cmd(&model, &cases, json).map(|_| true)
        }
        Command::Check { scenario } => cli::pipeline::check_cmd(&model, &scenario),
        Command::Export { scenario, out } => {
            cli::pipeline::export_cmd(&model, &scenario, &out).map(|_| true)
        }
        Command::Expected { scenario, out } => {
            cli::pipeline::expected_cmd(&model, &scenario, &out).map(|_| true)
        }
        Command::Compare {
            record,
            scenario,
            map,
            out,
            plots,
            rrd,
        } => cli::compare::compare_cmd(&model, &record, &scenario, map, &out, plots, rrd)
            .map(|_| true),
        Command::Iterate(args) => cli::iterate::iterate_cmd(&model, args).map(|_| true),
        Command::Tune { scenario, pd } => cli::tune::tune_cmd(&model, &scenario, pd).map(|_| true),
        Command::Sim { scenario } => cli::pipeline::sim_cmd(&model, &scenario),
        Command::Scenario {
            scenario,
            out,
            plots,
            rrd,
            spawn,
            convergence,
            overlay,
        } => {
            let file = cli::ScenarioFile {
                path: &scenario,
                overlays: &overlay,
            };
            cli::scenario::scenario_cmd(&model, file, out, plots, rrd, spawn, convergence)
        }
        Command::Rehearse {
            flight,
            rocket_axis,
            gyro,
            out,
            scenario,
            plots,
            rrd,
            overlay,
        } => {
            let base = cli::ScenarioFile {
                path: &scenario,
                overlays: &overlay,
            };
            let flight = cli::rehearse::FlightFiles {
                flight: &flight,
                gyro: gyro.as_deref(),
                rocket_axis,
            };
            cli::rehearse::rehearse_cmd(&model, flight, &out, base, plots, rrd)
        }
        Command::DesignTest { scenario, out } => {
            cli::compare::design_test_cmd(&model, &scenario, &out).map(|_| true)
        }
        Command::Sweep(args) => match (args.merge, args.sweep, args.out) {
            (Some(SweepCommand::Merge { shards, out, plots }), _, _) => {
                cli::sweep::merge_cmd(&shards, &out, plots)
            }
            (None, Some(sweep), Some(out)) => {
                cli::sweep::sweep_cmd(&model, &sweep, &out, args.shard.as_deref(), args.plots)
            }
            (None, None, _) => anyhow::bail!(
                "sweep: expected a sweep file (twin sweep SWEEP.toml --out DIR) or `merge`"
            ),
            (None, Some(_), None) => anyhow::bail!("sweep: expected --out DIR"),
        },
        Command::Regress {
            json,
            ch3_model,
            scenarios,
            plots,
        } => cli::regress::regress_cmd(
            &model,
            &cli::load_model(&ch3_model)?,
            &scenarios,
            json,
            plots.as_deref(),
        ),
    }
}

fn main() -> ExitCode {
    // A reader that closes the pipe (`twin sim … | head -1`) ends `twin` as it ends any
    // Unix tool, by SIGPIPE, instead of a panic in `println!` (Rust ignores SIGPIPE).
    #[cfg(unix)]
    // SAFETY: restoring the default action of one signal before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // Ctrl-C (or a scheduler's SIGTERM) ends a run without a trace: its staging folder
    // and partial files are removed, the previous results stay as they were.
    let _ = ctrlc::set_handler(|| {
        twin::output::run_dir::abandon_all();
        eprintln!("interrupted: nothing written; previous results are unchanged");
        std::process::exit(130);
    });
    match run(Cli::parse()) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
