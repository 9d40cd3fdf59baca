//! A loop driven by a rig's signals, as `flexlink rig` and the C and Python doors run it:
//! the Quanser link's encoder (counts) and strain gauge (rad) are read, the controller
//! (EKF + AMPC + super-twisting ISM) answers a voltage, the voltage drives the arm. The
//! "arm" here is flexlink's own plant so that the example runs anywhere; on a real one,
//! `read_sensors` and `apply` are your I/O and a clock paces the loop.
//!
//!     cargo run --release --example sensor_loop

use flexlink::scenario::Scenario;
use flexlink::sim::PlantStepper;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = Scenario::from_toml_str(include_str!("../../../scenarios/quanser_rfl.toml"))?;
    let names = scenario.measurement_names();
    let mut controller = scenario.measured_controller()?;
    let plant = scenario.plant.clone();
    let mut arm = PlantStepper::new(plant.clone(), &scenario.initial_state, 1e3)?;
    let dt = scenario.settings.step_s;
    let counts_per_rad = 4096.0 / std::f64::consts::TAU;
    let length = plant.length_m();
    // The sensors of a real rig: an encoder's whole counts and the gauge's tip angle.
    let read_sensors = |x: &[f64]| -> Vec<f64> {
        names
            .iter()
            .map(|n| match *n {
                "encoder" => (x[0] * counts_per_rad).round() / counts_per_rad,
                "strain" => plant.tip_deflection(x) / length,
                _ => 0.0,
            })
            .collect()
    };
    let (mut peak_v, mut t) = (0.0f64, 0.0);
    for _ in 0..scenario.settings.n_steps() {
        let y = read_sensors(arm.state());
        let command = controller.step_measured(t, &y)?;
        let volts = command.torque();
        peak_v = peak_v.max(volts.abs());
        // apply(volts): the plant integrates the held voltage over one sample.
        arm.step(volts, dt, t, t + dt)?;
        t += dt;
    }
    let x = arm.state();
    println!(
        "{} on {:?}: hub at {:.3} rad (reference {:.3}), peak {:.2} V, tip {:.2} mm",
        scenario.name,
        names,
        x[0],
        scenario.reference.theta_rad,
        peak_v,
        1e3 * plant.tip_deflection(x)
    );
    Ok(())
}
