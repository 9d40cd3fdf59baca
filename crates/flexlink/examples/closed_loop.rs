//! The paper's case 3 from the library: read a scenario, run its closed loop, read the
//! metrics of Table 3.
//!
//!     cargo run --release --example closed_loop

use flexlink::metrics::Metrics;
use flexlink::scenario::Scenario;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = Scenario::from_toml_str(include_str!("../../../scenarios/paper_case3.toml"))?;
    let trajectory = scenario.run(&mut |_| {})?;
    let m = Metrics::of(&trajectory, scenario.reference.theta_rad);
    println!("{}: {} samples", scenario.name, trajectory.len());
    println!(
        "  settling time (5 %): {:.4} s",
        m.settling_time_s.unwrap_or(f64::NAN)
    );
    println!("  max |q1|:            {:.4}", m.max_abs_q);
    println!("  max |tip|:           {:.1} mm", 1e3 * m.max_abs_tip_m);
    println!("  peak torque:         {:.3} N m", m.max_abs_u);
    Ok(())
}
