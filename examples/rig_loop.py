"""A rig loop in Python: read an encoder (counts) and a strain gauge (V), hand the
controller the measurement, write the voltage it answers to the amplifier.

The "rig" here is a stand-in — flexlink's own plant under RK4, an encoder that counts
4096 per turn and a gauge that outputs 2 V per rad of tip angle — so the example runs
anywhere. On a real arm, replace `read_encoder_counts`, `read_gauge_volts` and
`write_volts` with your I/O (a Quanser HIL card, a DAQ, a microcontroller's serial port)
and pace the loop with the rig's clock. Everything between them stays as it is.

    python examples/rig_loop.py            # prints the move and the peak voltage
"""

import math
import pathlib

import numpy as np

import flexlink

SCENARIO = pathlib.Path(__file__).resolve().parents[1] / "scenarios" / "quanser_rfl.toml"
COUNTS_PER_REV = 4096
GAUGE_V_PER_RAD = 2.0


class SimulatedRig:
    """The arm, its encoder and its gauge: what your I/O would be."""

    def __init__(self, scenario):
        self.plant = flexlink.Plant.from_scenario(scenario)
        self.x = np.array(scenario.initial_state)
        self.dt = scenario.step_s
        self.volts = 0.0
        self.length_m = 0.419

    def read_encoder_counts(self):
        return int(round(self.x[0] / (2 * math.pi) * COUNTS_PER_REV))

    def read_gauge_volts(self):
        tip_angle = self.plant.tip_deflection(self.x) / self.length_m
        return GAUGE_V_PER_RAD * tip_angle

    def write_volts(self, v):
        self.volts = v

    def wait_for_next_sample(self):
        # One RK4 step under the held voltage: the arm moves for one sample.
        f, x, u, h = self.plant.dynamics, self.x, self.volts, self.dt
        k1 = f(x, u); k2 = f(x + h / 2 * k1, u); k3 = f(x + h / 2 * k2, u); k4 = f(x + h * k3, u)
        self.x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def main():
    scenario = flexlink.Scenario.from_toml(SCENARIO)
    ctrl = flexlink.Controller.from_scenario(scenario)
    assert ctrl.measurement_names == ["encoder", "strain"] and ctrl.input_unit == "V"
    rig = SimulatedRig(scenario)
    peak = 0.0
    for k in range(scenario.n_steps):
        # Your units to the scenario's: counts to rad, gauge volts to rad (w(L)/L).
        theta = rig.read_encoder_counts() * 2 * math.pi / COUNTS_PER_REV
        strain = rig.read_gauge_volts() / GAUGE_V_PER_RAD
        volts = ctrl.step_measured(k * scenario.step_s, [theta, strain])
        rig.write_volts(volts)
        peak = max(peak, abs(volts))
        rig.wait_for_next_sample()
    print(f"hub at {math.degrees(rig.x[0]):.2f}° (target 45°), peak {peak:.2f} V")


if __name__ == "__main__":
    main()
