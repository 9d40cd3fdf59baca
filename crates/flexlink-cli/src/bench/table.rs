//! `flexlink bench`'s table for people: one block per part run.

use std::collections::BTreeMap;

use super::BenchReport;
use super::ampc::{AmpcBench, StepTimes};
use super::compare::CompareBench;
use super::ekf::EkfBench;
use super::identify::IdentifyBenches;
use super::measured::MeasuredBench;
use super::phases::PhaseCost;
use super::rig::RigBench;
use super::tune::TuneBench;

impl BenchReport {
    /// A human-readable table.
    pub fn table(&self) -> String {
        let mut s = format!(
            "kernel: {} (FLEXLINK_KERNEL=portable pins the portable one){}\n",
            self.kernel,
            if self.quick {
                "; --quick: smoke-test figures, not for quoting"
            } else {
                ""
            }
        );
        if let Some(a) = &self.ampc {
            s.push_str(&a.table(self.kernel));
        }
        if let Some(e) = &self.ekf {
            s.push_str(&e.table(self.kernel));
        }
        if let Some(m) = &self.measured {
            s.push_str(&m.table());
        }
        if let Some(c) = &self.compare {
            s.push_str(&c.table());
        }
        if let Some(i) = &self.identify {
            s.push_str(&i.table());
        }
        if let Some(t) = &self.tune {
            s.push_str(&t.table());
        }
        if let Some(r) = &self.rig {
            s.push_str(&r.table());
        }
        if let Some(f) = &self.firmware {
            s.push_str(&f.table());
        }
        s
    }
}

/// `map[k]`, NaN when absent.
fn at(map: &BTreeMap<String, f64>, k: &str) -> f64 {
    map.get(k).copied().unwrap_or(f64::NAN)
}

impl AmpcBench {
    fn table(&self, kernel: &str) -> String {
        let mut s = String::from("one 12x12 product:");
        for (name, ns) in &self.kernel_product_12x12_ns {
            s.push_str(&format!(" {name} {ns:.0} ns"));
        }
        s.push('\n');
        s.push_str(
            "AMPC step (linearize + discretize + horizon + move), Nc = 2, median:\n\
             \x20     Np     fast (µs)    dense (µs)   dense/fast\n",
        );
        let mut rows: Vec<(usize, &StepTimes)> = self
            .ampc_step_us
            .iter()
            .map(|(k, v)| (k.parse().unwrap_or(0), v))
            .collect();
        rows.sort_by_key(|r| r.0);
        for (np, t) in &rows {
            s.push_str(&format!(
                "{np:>8} {:>13.2} {:>13.1} {:>12.0}\n",
                t.fast,
                t.dense,
                t.dense / t.fast
            ));
        }
        if let (Some(a), Some(b)) = (
            self.ampc_step_us.get("2000"),
            self.ampc_step_us.get("20000"),
        ) {
            s.push_str(&format!(
                "fast step, Np = 20000 vs Np = 2000: {:.2}x\n",
                b.fast / a.fast
            ));
        }
        s.push_str(&format!(
            "with torque and rate limits (exact active-set QP), Np = 2000: {:.2} µs\n\
             with a soft tip bound at 20 instants, Np = 2000: {:.2} µs\n",
            self.ampc_step_constrained_np2000_us, self.ampc_step_output_constrained_np2000_us
        ));
        s.push_str(&format!(
            "AMPC step per mode count (beam model, Np = 2000), µs, kernel {kernel} | portable:\n"
        ));
        for (modes, ampc) in &self.ampc_step_modes_us {
            s.push_str(&format!(
                "{modes:>7} {ampc:>7.2} |{:>6.2}\n",
                at(&self.ampc_step_modes_portable_us, modes),
            ));
        }
        s.push_str(&self.phase_table(kernel));
        if let Some(t) = self.ampc_step_us.get("2000") {
            s.push_str(&format!(
                "real-time load at Ts = 1 ms, Np = 2000: {:.2} % of one core (median), \
                 p99 {:.2} µs, max {:.1} µs\n",
                t.fast / 10.0,
                self.ampc_step_np2000_p99_us,
                self.ampc_step_np2000_max_us
            ));
        }
        s.push_str(&format!(
            "10 s closed loop, Np = 2000 (10 000 steps, RK4 plant): {:.3} s\n\
             same with STISMC layer and sine disturbance: {:.3} s ({:+.1} %)\n",
            self.closed_loop_10s_np2000_s,
            self.closed_loop_10s_np2000_stismc_s,
            100.0 * (self.closed_loop_10s_np2000_stismc_s / self.closed_loop_10s_np2000_s - 1.0)
        ));
        s
    }

    /// The step by phase per mode count, its work and its share of the core's peak.
    fn phase_table(&self, kernel: &str) -> String {
        let mut s = String::new();
        let peak = self.peak_gflops.get(kernel).copied().unwrap_or(f64::NAN);
        s.push_str(&format!(
            "AMPC step by phase (beam model, Np = 2000, Nc = 2), median ns and kflop; \
             this core's peak in the {} kernel's instructions: {peak:.1} GFLOP/s\n",
            kernel
        ));
        s.push_str(
            "  modes   jacobian        zoh              horizon           solve      step    GFLOP/s  of peak\n",
        );
        for (modes, p) in &self.ampc_step_phases {
            let kflop = |ph: &PhaseCost| {
                ph.flops
                    .map_or("–".to_string(), |f| format!("{:.2}", f as f64 / 1e3))
            };
            s.push_str(&format!(
                "{modes:>7} {:>8.0}    {:>6.0} ({:>5})   {:>6.0} ({:>6})   {:>5.0} ({:>4}) {:>8.0} {:>8.2} {:>6.0} %\n",
                p.jacobian.ns,
                p.zoh.ns,
                kflop(&p.zoh),
                p.horizon.ns,
                kflop(&p.horizon),
                p.solve.ns,
                kflop(&p.solve),
                p.step_ns,
                p.gflops,
                100.0 * p.gflops / peak
            ));
        }
        s
    }
}

impl EkfBench {
    fn table(&self, kernel: &str) -> String {
        let mut s = format!(
            "EKF step per mode count (predict + correct, encoder + tip), µs, kernel {kernel} | portable:\n"
        );
        for (modes, ekf) in &self.ekf_step_modes_us {
            s.push_str(&format!(
                "{modes:>7} {ekf:>7.2} |{:>6.2}\n",
                at(&self.ekf_step_modes_portable_us, modes),
            ));
        }
        s
    }
}

impl MeasuredBench {
    fn table(&self) -> String {
        let mut s = String::new();
        s.push_str(
            "the rig's door (beam model, Np = 2000): state-driven step | from encoder + strain \
             through the EKF, median µs\n",
        );
        for (modes, m) in &self.controller_step_measured_us {
            s.push_str(&format!(
                "{modes:>7} {:>8.2} | {:>8.2}   ratio {:.2}\n",
                m.state_us, m.measured_us, m.ratio
            ));
        }
        s.push_str(&format!(
            "C ABI call overhead against the Rust call (same controller, same run): {:.3} µs\n",
            self.c_api_step_overhead_us
        ));
        s
    }
}

impl CompareBench {
    fn table(&self) -> String {
        let mut s = String::new();
        s.push_str(&format!(
            "compare, default matrix (7 controllers × 6 conditions, {} threads): {:.3} s\n",
            rayon::current_num_threads(),
            self.compare_default_matrix_s
        ));
        s
    }
}

impl IdentifyBenches {
    fn table(&self) -> String {
        let mut s = String::new();
        let id = &self.identify_20s_6params_s;
        s.push_str(&format!(
            "identify, paper preset, 6 parameters from a {} s 1 kHz log (one thread): {:.3} s, {} iterations, {} simulations ({:.1}/s), worst relative error {:.1e}\n",
            self.identify_synthetic_log_s,
            id.seconds, id.iterations, id.simulations, id.simulations_per_s, id.worst_relative_error
        ));
        if let Some(s_a) = self.identify_quanser_record_a_s {
            s.push_str(&format!(
                "identify, the real Quanser record A ({span} s at 1 kHz, {span} windows, 6 parameters): {s_a:.2} s\n",
                span = self.identify_record_a_span_s
            ));
        }
        if let Some(s_p) = self.identify_quanser_prediction_error_s {
            s.push_str(&format!(
                "identify, the same by one-step prediction error (one window, through the EKF): {s_p:.2} s\n"
            ));
        }
        s
    }
}

impl TuneBench {
    fn table(&self) -> String {
        let mut s = String::new();
        if let Some(rate) = self.tune_evaluations_per_s {
            s.push_str(&format!(
                "tune, 10 s closed loops at Np = 2000 judged per second ({} threads): {rate:.0}\n",
                rayon::current_num_threads()
            ));
        }
        if let Some(r) = &self.tune_ampc_vs_baselines {
            s.push_str(&format!(
                "tune, scenarios/tune/ampc_vs_baselines.toml: {} candidates ({} closed loops) in {:.1} s\n",
                r.evaluations, r.closed_loops, r.seconds
            ));
        }
        s
    }
}

impl RigBench {
    fn table(&self) -> String {
        let mut s = String::new();
        for (k, r) in &self.rig_loopback {
            match r {
                Some(r) => s.push_str(&format!(
                    "rig over loopback ({k}: {}), {} samples at 1 kHz: compute p50 {:.1} µs, p99.9 {:.1} µs; round trip p50 {:.0} µs, p99 {:.0} µs; late {}\n",
                    r.sched,
                    r.samples,
                    r.compute_us_p50.unwrap_or(f64::NAN),
                    r.compute_us_p999.unwrap_or(f64::NAN),
                    r.round_trip_us_p50.unwrap_or(f64::NAN),
                    r.round_trip_us_p99.unwrap_or(f64::NAN),
                    r.late
                )),
                None => s.push_str(&format!(
                    "rig over loopback ({k}): could not run: {}\n",
                    self.rig_loopback_errors
                        .get(k)
                        .map_or("unknown", String::as_str)
                )),
            }
        }
        s
    }
}
