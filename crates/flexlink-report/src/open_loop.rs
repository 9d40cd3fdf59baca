//! The files of `flexlink simulate`: the open-loop `trajectory.csv` and its figure.

use flexlink::model::FlexibleLink;
use flexlink::sim::Trajectory;

use crate::plot::{self, Figure, PALETTE, Series};
use crate::{ReportDir, ReportError};

/// `trajectory.csv` of an open-loop run and (with `plots`) its tip-deflection figure
/// under `title`.
pub fn write(
    out: &ReportDir,
    plant: &FlexibleLink,
    traj: &Trajectory,
    title: &str,
    plots: bool,
) -> Result<(), ReportError> {
    out.write("trajectory.csv", &crate::open_loop_csv(traj, plant)?)?;
    if plots {
        plot::save(
            out,
            "tip_deflection",
            &Figure {
                title: title.to_string(),
                y_label: "w(L) (m)".to_string(),
                y_log10: false,
                x_label: None,
                series: vec![Series {
                    label: format!("{} mode(s)", plant.n_modes()),
                    t: &traj.t,
                    y: &traj.tip_deflection,
                    color: PALETTE[0],
                    dashed: false,
                }],
            },
        )?;
    }
    Ok(())
}
