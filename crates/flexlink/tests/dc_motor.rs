//! The `dc-motor` actuator against its own equations: the stall torque in closed form,
//! the back-EMF's first-order lag of the rigid mode, and where the electrical power goes
//! over a run.

use flexlink::model::{DcMotor, FlexibleLink};
use flexlink::scenario::Scenario;
use flexlink::sim::PlantStepper;

/// The Quanser link on the SRV02 in volts, `extra` appended to its `[plant]`.
fn scenario(extra: &str) -> Scenario {
    Scenario::from_toml_str(&format!(
        "[plant]\npreset = \"quanser-rfl\"\n{extra}\n[actuator]\nkind = \"dc-motor\"\n"
    ))
    .unwrap()
}

#[test]
fn at_stall_the_hub_torque_is_the_closed_form_exactly() {
    let m = DcMotor::SRV02_HIGH_GEAR;
    let plant = scenario("").plant;
    let x = vec![0.0; plant.n_states()];
    for v in [-10.0, -1.5, 0.0, 3.25, 10.0] {
        // tau = eta_g K_g eta_m k_t V / R_m, written out from the manual's constants.
        let closed_form: f64 = 0.90 * 70.0 * 0.69 * 7.68e-3 * v / 2.6;
        // Exact but for the order of rounding: the model multiplies V by the stall gain
        // (k_u V), the formula divides by R_m last; they differ by at most two ulps.
        let ulps = 2.0 * f64::EPSILON * closed_form.abs();
        assert!(
            (m.hub_torque_nm(v, 0.0) - closed_form).abs() <= ulps,
            "V = {v}"
        );
        assert!(
            (plant.actuator_torque(&x, v) - closed_form).abs() <= ulps,
            "V = {v}"
        );
    }
    // The model's acceleration at stall is the torque-driven link's under that torque.
    let torque_link = FlexibleLink::new({
        let mut c = plant.coefficients().clone();
        c.actuator = flexlink::model::ActuatorModel::TORQUE;
        c
    })
    .unwrap();
    let (mut a, mut b) = (vec![0.0; 4], vec![0.0; 4]);
    plant.dynamics(&x, 5.0, &mut a).unwrap();
    torque_link
        .dynamics(&x, m.hub_torque_nm(5.0, 0.0), &mut b)
        .unwrap();
    for (p, q) in a.iter().zip(&b) {
        assert!((p - q).abs() <= 1e-15 * q.abs().max(1.0), "{a:?} vs {b:?}");
    }
}

#[test]
fn the_back_emf_makes_the_rigid_mode_a_first_order_lag() {
    // With the coupling removed the rigid mode is J theta'' = k_u V - (B_eq + b_emf)
    // theta': under a held voltage, theta_dot = (k_u V / B)(1 - exp(-t B / J)).
    let s = scenario("coupling = [0.0]");
    let plant = s.plant.clone();
    let m = DcMotor::SRV02_HIGH_GEAR;
    let k_u = m.torque_per_volt();
    let b = 0.015 + k_u * 70.0 * 7.68e-3; // B_eq + eta_g K_g^2 eta_m k_t k_m / R_m
    let j = plant.coefficients().rigid_inertia;
    let tau = j / b;
    assert!((plant.hub_damping() - b).abs() < 1e-15);
    let (v, dt) = (4.0, 1e-3);
    let mut stepper = PlantStepper::new(plant.clone(), &[0.0; 4], 1e3).unwrap();
    for k in 0..2000 {
        stepper
            .step(v, dt, k as f64 * dt, (k + 1) as f64 * dt)
            .unwrap();
        let t = (k + 1) as f64 * dt;
        let exact = k_u * v / b * (1.0 - (-t / tau).exp());
        // RK4's global error on an exponential at dt / tau = 0.014: about
        // (dt / tau)^4 / 120 per time constant, ~1e-10 of the final rate.
        let rate = stepper.state()[2];
        assert!(
            (rate - exact).abs() < 1e-8 * (k_u * v / b),
            "t = {t}: {rate} vs {exact}"
        );
    }
    // Quanser's own figure for this lag (SRV02 manual): tau of about 0.03 s for the bare
    // servo; the link's inertia makes it slower here.
    assert!(tau > 0.03 && tau < 0.2, "{tau}");
}

#[test]
fn electrical_power_is_mechanical_plus_copper_plus_gear_losses_over_a_run() {
    // Closed loop of the shipped Quanser scenario; over each sample the voltage is held
    // and the link is sub-stepped 200 times: the integral of V I equals the integral of
    // the hub's power (tau theta_dot) + I^2 R + the gear and motor losses, each step, and
    // the hub's power equals the link's energy change plus its own dissipation.
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/quanser_rfl.toml"
    );
    let s = Scenario::from_path(std::path::Path::new(path)).unwrap();
    let m = s.motor.expect("a dc-motor scenario");
    let traj = s.run(&mut |_| {}).unwrap();
    let plant = &s.plant;
    let (dt, sub) = (s.settings.step_s, 200);
    let h = dt / sub as f64;
    let (mut electrical, mut accounted, mut hub, mut link) = (0.0, 0.0, 0.0, 0.0);
    for k in (0..traj.len() - 1).step_by(5) {
        let v = traj.u[k];
        let mut stepper = PlantStepper::new(plant.clone(), traj.state(k), 1e3).unwrap();
        let e0 = plant.energy(stepper.state());
        let power = |x: &[f64]| {
            let p = m.power_balance(v, x[2]);
            let tau = plant.actuator_torque(x, v);
            (p, tau * x[2] - plant.dissipated_power(x))
        };
        let (mut p_prev, mut net_prev) = power(stepper.state());
        let (mut el, mut acc, mut hub_k, mut net) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..sub {
            stepper
                .step(v, h, i as f64 * h, (i + 1) as f64 * h)
                .unwrap();
            let (p, n) = power(stepper.state());
            // Each balance holds pointwise to rounding.
            let sum = p.mechanical_w + p.copper_w + p.gear_w;
            assert!((p.electrical_w - sum).abs() <= 1e-12 * p.electrical_w.abs().max(1e-3));
            el += 0.5 * h * (p.electrical_w + p_prev.electrical_w);
            acc += 0.5 * h * (sum + p_prev.mechanical_w + p_prev.copper_w + p_prev.gear_w);
            hub_k += 0.5 * h * (p.mechanical_w + p_prev.mechanical_w);
            net += 0.5 * h * (n + net_prev);
            (p_prev, net_prev) = (p, n);
        }
        electrical += el;
        accounted += acc;
        hub += hub_k;
        link += plant.energy(stepper.state()) - e0 + (hub_k - net);
    }
    assert!(electrical > 0.0);
    assert!(
        (electrical - accounted).abs() < 1e-12 * electrical,
        "{electrical} vs {accounted}"
    );
    // Trapezoid over 200 sub-steps of a smooth signal: relative error ~ (h / T)^2 with
    // the fastest time scale T ~ 0.05 s, far below 1e-6.
    assert!((hub - link).abs() < 1e-6 * electrical, "{hub} vs {link}");
}

/// The Quanser link on the SRV02 with an amplifier dead zone of `dz` volts.
fn with_dead_zone(dz: f64) -> Scenario {
    Scenario::from_toml_str(&format!(
        "[plant]\npreset = \"quanser-rfl\"\n[actuator]\nkind = \"dc-motor\"\ndead_zone_v = {dz:?}\n"
    ))
    .unwrap()
}

/// The hub angle after 0.5 s of the constant voltage `v` from rest.
fn hub_after(plant: &FlexibleLink, v: f64) -> f64 {
    let mut s = PlantStepper::new(plant.clone(), &vec![0.0; plant.n_states()], 1e3).unwrap();
    let dt = 1e-3;
    for k in 0..500 {
        s.step(v, dt, k as f64 * dt, (k + 1) as f64 * dt).unwrap();
    }
    s.state()[0]
}

#[test]
fn a_dead_zone_swallows_small_commands_and_shifts_large_ones() {
    let dz = with_dead_zone(0.5);
    let none = with_dead_zone(0.0);
    // Inside the dead zone nothing moves; exactly as if no voltage were applied.
    assert_eq!(hub_after(&dz.plant, 0.49), 0.0);
    assert_eq!(hub_after(&dz.plant, -0.5), 0.0);
    // Outside it the arm feels V - 0.5 (to the rounding of that subtraction).
    for v in [0.75, -2.0, 4.0] {
        let shifted = hub_after(&none.plant, v - 0.5f64.copysign(v));
        let got = hub_after(&dz.plant, v);
        assert!(
            (got - shifted).abs() <= 1e-12 * shifted.abs(),
            "{v}: {got} vs {shifted}"
        );
        assert!(got != 0.0);
    }
    // The controller's model does not carry it: its AMPC keeps its input gain at rest.
    assert_eq!(dz.plant.coefficients().actuator.dead_zone, 0.5);
    assert_eq!(dz.model.coefficients().actuator.dead_zone, 0.0);
    assert_eq!(none.model, none.plant);
}

#[test]
fn a_bad_dead_zone_names_its_key() {
    for (text, why) in [
        (
            "[actuator]\nkind = \"dc-motor\"\ndead_zone_v = -0.1\n",
            "dead_zone_v",
        ),
        (
            "[actuator]\nkind = \"dc-motor\"\ndead_zone_v = 10.0\n",
            "below voltage_limit_v",
        ),
        (
            "[actuator]\nkind = \"torque\"\ndead_zone_v = 0.2\n",
            "dc-motor",
        ),
    ] {
        let e = Scenario::from_toml_str(text).unwrap_err().to_string();
        assert!(
            e.contains("actuator.dead_zone_v") && e.contains(why),
            "{text}: {e}"
        );
    }
}
