//! `twin regress`: every thesis regression, as a table or JSON.

use std::path::Path;

use anyhow::Result;

use twin::model::RigModel;
use twin::output::run_dir::RunDir;
use twin::regress;

pub fn regress_cmd(
    model: &RigModel,
    ch3_model: &RigModel,
    scenarios: &Path,
    as_json: bool,
    plots: Option<&Path>,
) -> Result<bool> {
    let mut rows = regress::chapter2(model)?;
    rows.extend(regress::chapter3(ch3_model)?);
    let mut run = plots.map(RunDir::begin).transpose()?;
    if let Some(run) = &mut run {
        let mut figures = twin::output::plots::chapter2_figures(model);
        figures.extend(twin::output::plots::chapter3_figures(
            &regress::chapter3_cases(ch3_model)?,
        ));
        super::write_figures(run, &figures, std::io::stderr())?;
    }
    rows.extend(regress::chapter6_single_axis(model, scenarios).map_err(anyhow::Error::msg)?);
    rows.extend(regress::chapter6_mixed(model, scenarios).map_err(anyhow::Error::msg)?);
    rows.extend(regress::corrected_mixed(model, scenarios).map_err(anyhow::Error::msg)?);
    if let Some(run) = run {
        run.finish(serde_json::json!({
            "command": "regress",
            "twin_version": env!("CARGO_PKG_VERSION"),
            "rows": rows,
        }))?;
    }
    if as_json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        println!(
            "{:<14} {:<42} {:>16} {:>18} {:>38}  verdict",
            "figure", "quantity", "thesis", "twin", "deviation"
        );
        for r in &rows {
            let verdict = match r.verdict {
                regress::Verdict::Pass => "pass".to_string(),
                regress::Verdict::DocumentedDeviation => {
                    format!("documented deviation: {}", r.reason)
                }
                regress::Verdict::Fail => format!("FAIL: {}", r.reason),
            };
            println!(
                "{:<14} {:<42} {:>16} {:>18} {:>38}  {verdict}",
                r.figure, r.quantity, r.thesis, r.twin, r.deviation
            );
        }
    }
    Ok(regress::all_pass(&rows))
}
