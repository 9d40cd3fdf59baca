//! The files of the two many-run studies, `flexlink sweep` and `flexlink montecarlo`:
//! the table as Markdown and CSV, and `report.html`.

use flexlink::studies::sweep::{self, SweepPoint};

use crate::{ReportDir, ReportError};

/// Which study a table belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Study {
    /// A grid of set values: one row per point.
    Sweep,
    /// Random draws: the distribution of every metric, with histograms.
    MonteCarlo,
}

impl Study {
    /// The base name of its files (`sweep.md`, `montecarlo.csv`).
    pub fn file_stem(self) -> &'static str {
        match self {
            Study::Sweep => "sweep",
            Study::MonteCarlo => "montecarlo",
        }
    }
}

/// Write `STEM.md`, `STEM.csv` and `report.html` of `points`; `scenarios` are the
/// `(name, text)` the study ran, `inputs` what it varied and how, in words (shown first
/// in the report). Returns the Markdown table.
pub fn write(
    out: &ReportDir,
    study: Study,
    points: &[SweepPoint],
    scenarios: &[(String, String)],
    inputs: &[String],
) -> Result<String, ReportError> {
    let stem = study.file_stem();
    let md = match study {
        Study::Sweep => sweep::markdown(points),
        Study::MonteCarlo => sweep::summary_markdown(points),
    };
    out.write(&format!("{stem}.md"), md.as_bytes())?;
    let csv = sweep::csv(points).map_err(|e| ReportError::Encode {
        path: format!("{stem}.csv"),
        reason: e.to_string(),
    })?;
    out.write(&format!("{stem}.csv"), &csv)?;
    let html = crate::html::study_page(
        out,
        &format!("flexlink {stem}"),
        &md,
        points,
        study == Study::MonteCarlo,
        scenarios,
        inputs,
    );
    out.write("report.html", html.as_bytes())?;
    Ok(md)
}
