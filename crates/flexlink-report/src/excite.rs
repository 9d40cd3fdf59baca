//! `flexlink excite`'s files: the designed excitation, the simulated experiment's log
//! (in the columns `flexlink identify` reads), `excite.json` and the figures.

use std::fmt::Write as _;

use crate::{ReportDir, ReportError};
use flexlink::identify::{ExcitationSpec, ExperimentLog, limit_of};
use flexlink::scenario::Scenario;

use crate::plot::{self, Figure, line};

/// Write the excitation `(t, u)` designed by `spec` and the experiment `log` it drove
/// into `dir` (figures when `plots`).
pub fn write(
    dir: &ReportDir,
    scenario: &Scenario,
    spec: &ExcitationSpec,
    (t, u): (&[f64], &[f64]),
    log: &ExperimentLog,
    plots: bool,
) -> Result<(), ReportError> {
    let mut excitation = String::from("t,u\n");
    for (t, u) in t.iter().zip(u) {
        let _ = writeln!(excitation, "{t},{u}");
    }
    dir.write("excitation.csv", excitation.as_bytes())?;
    let mut csv = format!("t,u,{}\n", log.names.join(","));
    for k in 0..log.len() {
        let _ = write!(csv, "{},{}", log.t[k], log.u[k]);
        for c in &log.channels {
            let _ = write!(csv, ",{}", c[k]);
        }
        csv.push('\n');
    }
    dir.write("log.csv", csv.as_bytes())?;
    let unit = scenario.input_unit();
    dir.write_json(
        "excite.json",
        &serde_json::json!({
            "signal": format!("{:?}", spec.signal).to_lowercase(),
            "duration_s": spec.duration_s,
            "amplitude": spec.amplitude,
            "input_unit": unit,
            "band_hz": [spec.band_hz.0, spec.band_hz.1],
            "closed_loop_kp": spec.closed_loop_kp,
            "seed": spec.seed,
            "samples": log.len(),
            "input_limit": limit_of(scenario),
            "channels": log.names,
        }),
    )?;
    if plots {
        plot::save(
            dir,
            "input",
            &Figure {
                title: format!("Excitation ({:?}) and the applied input", spec.signal),
                y_label: format!("u ({unit})"),
                y_log10: false,
                x_label: None,
                series: vec![
                    line("applied input u", &log.t, &log.u, 0, false),
                    line("excitation", t, u, 1, true),
                ],
            },
        )?;
        for (c, name) in log.names.iter().enumerate() {
            plot::save(
                dir,
                &format!("log_{name}"),
                &Figure {
                    title: format!("Simulated {name} during the experiment"),
                    y_label: name.clone(),
                    y_log10: false,
                    x_label: None,
                    series: vec![line(name, &log.t, &log.channels[c], 0, false)],
                },
            )?;
        }
    }
    Ok(())
}
