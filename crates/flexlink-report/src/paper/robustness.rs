//! The paper's robustness figures (Figs. 6–9 and their deviation panels): the
//! disturbed runs against the nominal one, each ISM variant against the disturbance.

use flexlink::sim::Trajectory;
use flexlink::studies::paper::CaseResult;

use crate::plot::{self, Figure, line};
use crate::{ReportDir, ReportError};

/// Samples per window of the deviation envelope (50 ms at the paper's 1 ms step).
const ENVELOPE_WINDOW: usize = 50;

/// `(window centre times, log10 of the largest |a - b| in each window)`, floored at
/// 1e-12. The envelope hides the zero crossings, which on a log scale would draw
/// spikes down to the floor at every sign change.
fn log_deviation_envelope(t: &[f64], a: &[f64], b: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let dev: Vec<f64> = a.iter().zip(b).map(|(x, y)| (x - y).abs()).collect();
    // Whole windows only: a last window of one sample would show a spurious dip.
    dev.chunks_exact(ENVELOPE_WINDOW)
        .zip(t.chunks_exact(ENVELOPE_WINDOW))
        .map(|(d, tw)| {
            let peak = d.iter().copied().fold(0.0, f64::max);
            (0.5 * (tw[0] + tw[tw.len() - 1]), peak.max(1e-12).log10())
        })
        .unzip()
}

/// Companions to Figs. 8–9, which the eye cannot tell apart: the deviation from the
/// nominal run, on a log scale, for every disturbed case without mismatch.
fn deviation_figures(
    out: &ReportDir,
    nominal: &CaseResult,
    runs: &[CaseResult],
) -> Result<(), ReportError> {
    let cases: Vec<&CaseResult> = runs
        .iter()
        .filter(|r| !r.scenario.name.contains("mismatch"))
        .collect();
    for (stem, what, unit, get) in [
        (
            "fig8b_theta_deviation",
            "θ",
            "rad",
            Trajectory::theta as fn(&Trajectory) -> Vec<f64>,
        ),
        ("fig9b_q_deviation", "q₁", "m", Trajectory::q),
    ] {
        let reference = get(&nominal.trajectory);
        let curves: Vec<(Vec<f64>, Vec<f64>)> = cases
            .iter()
            .map(|r| log_deviation_envelope(&r.trajectory.t, &get(&r.trajectory), &reference))
            .collect();
        let series = cases
            .iter()
            .zip(&curves)
            .enumerate()
            .map(|(i, (r, (t, y)))| line(&r.scenario.name, t, y, i, false))
            .collect();
        plot::save(
            out,
            stem,
            &Figure {
                title: format!(
                    "Fig. {}b: deviation of {what} from the nominal run (50 ms envelope)",
                    if stem.starts_with("fig8") { 8 } else { 9 }
                ),
                y_label: format!("|{what} − nominal {what}|, 50 ms peak ({unit})"),
                y_log10: true,
                x_label: None,
                series,
            },
        )?;
    }
    Ok(())
}

/// Figs. 6–9 of the paper.
pub(super) fn robustness_figures(
    out: &ReportDir,
    nominal: &CaseResult,
    runs: &[CaseResult],
) -> Result<(), ReportError> {
    let by_file = |needle: &str| runs.iter().find(|r| r.scenario.name.contains(needle));
    let (Some(stismc), Some(open)) = (by_file("STISMC Eq. (34)"), by_file("no ISM")) else {
        return Ok(());
    };
    fig6(out, stismc)?;
    fig7(out, stismc, runs)?;
    fig8_and_9(out, nominal, open, stismc)?;
    deviation_figures(out, nominal, runs)?;
    Ok(())
}

/// Fig. 6: the nominal and the disturbed control of the STISMC Eq. (34) run.
fn fig6(out: &ReportDir, stismc: &CaseResult) -> Result<(), ReportError> {
    let t = &stismc.trajectory.t;
    let disturbed_torque: Vec<f64> = stismc
        .trajectory
        .u_nom
        .iter()
        .zip(&stismc.trajectory.disturbance)
        .map(|(u, v)| u + v)
        .collect();
    plot::save(
        out,
        "fig6_torque_disturbed",
        &Figure {
            title: "Fig. 6: nominal and disturbed control, STISMC Eq. (34) run".to_string(),
            y_label: "τ (N m)".to_string(),
            y_log10: false,
            x_label: None,
            // The AMPC re-linearizes at the measured state, which carries the layer's
            // high-frequency correction: that is the sample-to-sample jitter of u_nom.
            series: vec![
                line(
                    "nominal torque (jitter: the ISM's correction seen in the measured state)",
                    t,
                    &stismc.trajectory.u_nom,
                    0,
                    false,
                ),
                line(
                    "nominal torque + disturbance v",
                    t,
                    &disturbed_torque,
                    1,
                    false,
                ),
            ],
        },
    )?;
    Ok(())
}

/// Fig. 7: each ISM variant's torque against the negated disturbance, and Fig. 7b, what
/// each leaves uncompensated.
fn fig7(out: &ReportDir, stismc: &CaseResult, runs: &[CaseResult]) -> Result<(), ReportError> {
    let by_file = |needle: &str| runs.iter().find(|r| r.scenario.name.contains(needle));
    let t = &stismc.trajectory.t;
    let minus_v: Vec<f64> = stismc.trajectory.disturbance.iter().map(|v| -v).collect();
    let mut fig7 = vec![line(
        "ISM torque, Eq. (34), paper gains",
        t,
        &stismc.trajectory.u_ism,
        0,
        false,
    )];
    if let Some(r) = by_file("Eq. (35), paper gains") {
        fig7.push(line(
            "ISM torque, Eq. (35), paper gains",
            t,
            &r.trajectory.u_ism,
            1,
            false,
        ));
    }
    if let Some(r) = by_file("Eq. (35), proposed gains") {
        fig7.push(line(
            "ISM torque, Eq. (35), proposed gains",
            t,
            &r.trajectory.u_ism,
            2,
            false,
        ));
    }
    fig7.push(line("−v (the disturbance, negated)", t, &minus_v, 4, true));
    plot::save(
        out,
        "fig7_ism_vs_disturbance",
        &Figure {
            title: "Fig. 7: ISM control and equivalent disturbance".to_string(),
            y_label: "τ (N m)".to_string(),
            y_log10: false,
            x_label: None,
            series: fig7,
        },
    )?;
    fig7b(out, stismc, runs)
}

/// Fig. 7b: what each ISM variant leaves uncompensated, `u_ism + v`. Fig. 7's curves
/// coincide with `-v` where the layer works: the remainder is the message, on a panel
/// and a scale of its own.
fn fig7b(out: &ReportDir, stismc: &CaseResult, runs: &[CaseResult]) -> Result<(), ReportError> {
    let by_file = |needle: &str| runs.iter().find(|r| r.scenario.name.contains(needle));
    let t = &stismc.trajectory.t;
    let variants: Vec<(&str, &CaseResult)> = [
        ("Eq. (34), paper gains", Some(stismc)),
        ("Eq. (35), paper gains", by_file("Eq. (35), paper gains")),
        (
            "Eq. (35), proposed gains",
            by_file("Eq. (35), proposed gains"),
        ),
    ]
    .into_iter()
    .filter_map(|(name, r)| r.map(|r| (name, r)))
    .collect();
    let residuals: Vec<Vec<f64>> = variants
        .iter()
        .map(|(_, r)| {
            r.trajectory
                .u_ism
                .iter()
                .zip(&r.trajectory.disturbance)
                .map(|(u, v)| u + v)
                .collect()
        })
        .collect();
    plot::save(
        out,
        "fig7b_ism_residual",
        &Figure {
            title: "Fig. 7b: what the ISM leaves uncompensated (ISM torque + v)".to_string(),
            y_label: "ISM torque + v (N m)".to_string(),
            y_log10: false,
            x_label: None,
            series: variants
                .iter()
                .zip(&residuals)
                .enumerate()
                .map(|(i, ((name, _), r))| line(name, t, r, i, false))
                .collect(),
        },
    )?;
    Ok(())
}

/// Figs. 8 and 9: the angle and the first mode, nominal, disturbed without ISM and with
/// the STISMC, with their setpoints.
fn fig8_and_9(
    out: &ReportDir,
    nominal: &CaseResult,
    open: &CaseResult,
    stismc: &CaseResult,
) -> Result<(), ReportError> {
    let t = &stismc.trajectory.t;
    for (stem, title, y_label, get) in [
        (
            "fig8_theta_disturbed",
            "Fig. 8: nominal and disturbed angular positions",
            "θ (rad)",
            Trajectory::theta as fn(&Trajectory) -> Vec<f64>,
        ),
        (
            "fig9_q_disturbed",
            "Fig. 9: nominal and disturbed modal coordinates",
            "q₁ (m)",
            Trajectory::q,
        ),
    ] {
        let (n, o, s) = (
            get(&nominal.trajectory),
            get(&open.trajectory),
            get(&stismc.trajectory),
        );
        let mut series = vec![
            line("nominal", t, &n, 0, false),
            line("disturbed, no ISM", t, &o, 1, false),
            line("disturbed, STISMC Eq. (34)", t, &s, 2, false),
        ];
        // The setpoint of the output drawn (θ_ref for Fig. 8, q_ref for Fig. 9).
        let setpoint = vec![nominal.scenario.ampc.reference[stem.contains("q_") as usize]; t.len()];
        series.push(line(
            if stem.contains("theta") {
                "θ reference"
            } else {
                "q₁ reference"
            },
            t,
            &setpoint,
            4,
            true,
        ));
        plot::save(
            out,
            stem,
            &Figure {
                title: format!(
                    "{title} (coinciding: Fig. {}b shows the deviations)",
                    if stem.starts_with("fig8") { 8 } else { 9 }
                ),
                y_label: y_label.to_string(),
                y_log10: false,
                x_label: None,
                series,
            },
        )?;
    }
    Ok(())
}
