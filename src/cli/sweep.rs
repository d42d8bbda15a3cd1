//! `twin sweep`: a sweep's runs in parallel (or a shard of them), streamed to its table,
//! summarised; `twin sweep merge`: shards joined into the table one machine would have
//! written.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use rayon::prelude::*;

use super::{Progress, write_figures};
use twin::model::RigModel;
use twin::output::run_dir::RunDir;
use twin::output::table::{self, Layout, TableWriter};
use twin::study::{AXES, cost};
use twin::sweep::{self, RunResult, Summary, Sweep};

/// Runs per batch: each batch runs in parallel, then goes to the table as a row group,
/// so that memory does not grow with the number of runs.
const BATCH: usize = 64;

/// `K/N` → (K, N), 1 ≤ K ≤ N.
fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let parsed = text.split_once('/').and_then(|(k, n)| {
        Some((
            k.trim().parse::<usize>().ok()?,
            n.trim().parse::<usize>().ok()?,
        ))
    });
    match parsed {
        Some((k, n)) if k >= 1 && k <= n => Ok((k, n)),
        _ => bail!(
            "--shard {text}: expected K/N with 1 ≤ K ≤ N, e.g. 3/8 (a Slurm array's $SLURM_ARRAY_TASK_ID + 1 of its count)"
        ),
    }
}

/// The error columns the summary and figures need: per axis, the RMS error against the
/// thesis of each run, and each parameter's values.
struct Columns {
    values: Vec<Vec<f64>>,
    errors: [Vec<f64>; 6],
    error_index: [usize; 6],
}

impl Columns {
    fn new(parameters: usize, metrics: &[String]) -> Self {
        let error_index = std::array::from_fn(|c| {
            metrics
                .iter()
                .position(|m| *m == format!("rms_error_vs_thesis_{}", AXES[c]))
                .expect("every table has the thesis errors")
        });
        Self {
            values: vec![Vec::new(); parameters],
            errors: Default::default(),
            error_index,
        }
    }

    fn push(&mut self, rows: &[RunResult]) {
        for r in rows {
            for (column, v) in self.values.iter_mut().zip(&r.sample.values) {
                column.push(*v);
            }
            for c in 0..6 {
                self.errors[c].push(r.metrics[self.error_index[c]]);
            }
        }
    }
}

pub fn sweep_cmd(
    model: &RigModel,
    path: &Path,
    dir: &Path,
    shard: Option<&str>,
    plots: bool,
) -> Result<bool> {
    let sweep = Sweep::load(path)?;
    let (k, n) = shard.map(parse_shard).transpose()?.unwrap_or((1, 1));
    let runs = sweep::shard_range(sweep.runs(), k, n);
    let centre = sweep
        .centre_scenario()
        .map_err(anyhow::Error::msg)
        .with_context(|| path.display().to_string())?;
    let options = twin::study::Options {
        budget: sweep.budget,
        frames_per_s: 0.0,
        convergence: false,
    };
    let one = cost::estimate(model, &centre, centre.profile.duration_s, options);
    let threads = rayon::current_num_threads().max(1);
    let count = runs.len();
    let total = cost::Cost {
        physics_steps: one.physics_steps * count as u64,
        motions: one.motions,
        wall_s: one.wall_s * count as f64 / threads.min(count.max(1)) as f64,
        memory_bytes: one.memory_bytes * threads as f64,
    };
    let size = format!("{}: {count} runs of {}", path.display(), centre.name);
    total.check(&size).map_err(anyhow::Error::msg)?;
    let mut run = RunDir::begin(dir)?;
    let layout = Layout {
        parameters: sweep.parameters.iter().map(|p| p.path.clone()).collect(),
        metrics: sweep.metric_names(),
        metadata: [
            ("twin.sweep", sweep.name.clone()),
            ("twin.seed", sweep.seed.to_string()),
            ("twin.runs", sweep.runs().to_string()),
            ("twin.parameters", sweep.parameters.len().to_string()),
            ("twin.shard", format!("{k}/{n}")),
            ("twin.version", env!("CARGO_PKG_VERSION").to_string()),
        ]
        .into_iter()
        .map(|(key, v)| (key.to_string(), v))
        .collect(),
    };
    let mut writer = TableWriter::create(&run.path().join("results.parquet"), layout.clone())?;
    run.add("results.parquet");
    let mut columns = Columns::new(layout.parameters.len(), &layout.metrics);
    let started = std::time::Instant::now();
    let progress = Progress::start(&total, &size);
    let indices: Vec<usize> = runs.clone().collect();
    for batch in indices.chunks(BATCH) {
        let rows: Vec<RunResult> = batch
            .par_iter()
            .map(|&i| sweep.run(model, sweep.sample(i)))
            .collect();
        writer.write(&rows)?;
        columns.push(&rows);
    }
    writer.finish()?;
    drop(progress);
    let wall_s = started.elapsed().as_secs_f64();
    let summary = sweep::summarise(&layout.parameters, &columns.values, &columns.errors);
    finish(
        run,
        &sweep.name,
        &layout,
        &summary,
        &columns,
        plots,
        serde_json::json!({
            "command": "sweep",
            "sweep": path.display().to_string(),
            "shard": format!("{k}/{n}"),
            "runs": [runs.start, runs.end],
            "wall_s": wall_s,
        }),
    )?;
    println!(
        "sweep `{}`: runs {}..{} of {} (shard {k}/{n}) in {wall_s:.1} s, {} in {}",
        sweep.name,
        runs.start,
        runs.end,
        sweep.runs(),
        if summary.failed > 0 {
            format!("{} failed", summary.failed)
        } else {
            "none failed".into()
        },
        dir.display()
    );
    print_summary(&summary);
    Ok(true)
}

/// Writes the summary, the figures and the report, and moves the run into place.
fn finish(
    mut run: RunDir,
    name: &str,
    layout: &Layout,
    summary: &Summary,
    columns: &Columns,
    plots: bool,
    mut report: serde_json::Value,
) -> Result<()> {
    run.write("summary.json", &serde_json::to_string_pretty(summary)?)?;
    if plots {
        let figures = twin::output::plots::sweep_figures(name, summary, &columns.errors);
        write_figures(&mut run, &figures, std::io::stdout())?;
    }
    report["table"] = serde_json::json!({
        "parameters": layout.parameters,
        "metrics": layout.metrics,
        "metadata": layout.metadata,
    });
    run.finish(report)?;
    Ok(())
}

fn print_summary(summary: &Summary) {
    println!(
        "\n{:<5} {:>12} {:>12} {:>12} {:>12}  driver (rank correlation); RMS error against the thesis, m/s² and rad/s",
        "axis", "mean", "5 %", "median", "95 %"
    );
    for (name, a) in AXES.iter().zip(&summary.axes) {
        let driver = a.driver.as_ref().map_or("—".to_string(), |d| {
            let i = summary.parameters.iter().position(|p| p == d).unwrap_or(0);
            format!("{d} ({:+.2})", a.rank_correlation[i])
        });
        println!(
            "{name:<5} {:>12.4e} {:>12.4e} {:>12.4e} {:>12.4e}  {driver}",
            a.mean, a.p5, a.p50, a.p95
        );
    }
}

/// Joins the tables of `dirs` (shards of one sweep) into `out`: the same rows, in run
/// order, as one machine would have written; refused if the shards are of different
/// sweeps, overlap, or leave runs out.
pub fn merge_cmd(dirs: &[PathBuf], out: &Path, plots: bool) -> Result<bool> {
    if dirs.is_empty() {
        bail!("sweep merge: expected the shards' folders");
    }
    let mut layout: Option<Layout> = None;
    let mut rows = Vec::new();
    for dir in dirs {
        let file = dir.join("results.parquet");
        let (l, r) = table::read(&file)?;
        let same = |a: &Layout| {
            let key = |l: &Layout| {
                let mut m = l.metadata.clone();
                m.remove("twin.shard");
                (l.parameters.clone(), l.metrics.clone(), m)
            };
            key(a) == key(&l)
        };
        match &layout {
            Some(first) if !same(first) => bail!(
                "{}: not a shard of the same sweep as {} (sweep, seed, runs, columns or version differ)",
                file.display(),
                dirs[0].join("results.parquet").display()
            ),
            Some(_) => {}
            None => layout = Some(l),
        }
        rows.extend(r);
    }
    let mut layout = layout.expect("at least one shard");
    rows.sort_by_key(|r| r.sample.run);
    let runs: usize = layout.metadata["twin.runs"].parse().unwrap_or(0);
    if let Some(w) = rows.windows(2).find(|w| w[0].sample.run == w[1].sample.run) {
        bail!(
            "sweep merge: run {} is in two shards; expected each run once",
            w[0].sample.run
        );
    }
    let missing: Vec<usize> = {
        let have: std::collections::HashSet<usize> = rows.iter().map(|r| r.sample.run).collect();
        (0..runs).filter(|k| !have.contains(k)).collect()
    };
    if let Some(first) = missing.first() {
        bail!(
            "sweep merge: {} of the sweep's {runs} runs are in no shard given (the first: run {first}); expected every shard's folder",
            missing.len()
        );
    }
    layout.metadata.insert("twin.shard".into(), "1/1".into());
    let mut run = RunDir::begin(out)?;
    let mut writer = TableWriter::create(&run.path().join("results.parquet"), layout.clone())?;
    run.add("results.parquet");
    let mut columns = Columns::new(layout.parameters.len(), &layout.metrics);
    for batch in rows.chunks(BATCH) {
        writer.write(batch)?;
        columns.push(batch);
    }
    writer.finish()?;
    let summary = sweep::summarise(&layout.parameters, &columns.values, &columns.errors);
    let name = layout.metadata["twin.sweep"].clone();
    finish(
        run,
        &name,
        &layout,
        &summary,
        &columns,
        plots,
        serde_json::json!({
            "command": "sweep merge",
            "shards": dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>(),
            "runs": [0, runs],
        }),
    )?;
    println!(
        "merged {} shards of sweep `{name}`: {runs} runs in {}",
        dirs.len(),
        out.display()
    );
    print_summary(&summary);
    Ok(true)
}
