"""flexlink on a Quanser Rotary Flexible Link, through Quanser's HIL Python API.

The loop runs at the data-acquisition card's hardware clock: a HIL reader task samples
the hub encoder and the FLEXGAGE strain gauge every period, `Controller.step_measured`
turns the two readings into the motor voltage, `write_analog` drives the amplifier, and
the card's own watchdog zeroes the amplifier output if this program stops reloading it
(a crash, a hang, a pulled USB cable).

    python python/examples/quanser_bridge.py scenarios/quanser_rfl_identified.toml \
        --board q2_usb --gauge-rad-per-v 0.0455 --duration 10

Requires Quanser's `quanser.hardware` package (QUARC or the Quanser SDK) and a card;
neither can be installed in flexlink's CI, so `python/tests/test_quanser_bridge.py`
runs this same file against a stand-in module with the same call signatures that plays
flexlink's plant. What was checked is the call sequence and the closed loop, not the
card: try it first with the amplifier disabled, and with `--duration 1`.

Channels (SRV02 + FLEXGAGE wiring of Quanser's lab material): encoder 0 is the hub,
analog input 0 the strain gauge, analog output 0 the amplifier's command. The gauge's
calibration `--gauge-rad-per-v` is your rig's (deflect the tip by a known angle and read
the volts); the scenario's strain channel is in rad (`units = "rad"`).
"""

import argparse
import array
import math
import signal

import flexlink

ENCODER_CHANNEL = 0
GAUGE_CHANNEL = 0
AMPLIFIER_CHANNEL = 0


def run(scenario, board_type="q2_usb", board_identifier="0", gauge_rad_per_v=None,
        duration_s=5.0, counts_per_rev=4096, encoder_sign=1.0, watchdog_s=0.05, hil=None):
    """Run the scenario's controller on the card for `duration_s`; returns the log as a
    dict of lists (`t`, `u`, `encoder`, `strain`) and why it stopped (`stop`). `hil`
    is the `quanser.hardware` module (imported when not given)."""
    if hil is None:
        import quanser.hardware as hil
    if gauge_rad_per_v is None:
        raise ValueError("gauge_rad_per_v: give your gauge's calibration (rad per volt)")
    if not isinstance(scenario, flexlink.Scenario):
        scenario = flexlink.Scenario.from_toml(scenario)
    controller = flexlink.Controller.from_scenario(scenario)
    names = controller.measurement_names
    if names != ["encoder", "strain"]:
        raise ValueError(f"the bridge reads encoder + strain; the scenario's channels are {names}")
    frequency = 1.0 / scenario.step_s
    samples = int(round(duration_s * frequency))
    try:
        limit = float(scenario.get("actuator.voltage_limit_v"))
    except KeyError:
        limit = 10.0  # the SRV02 amplifier's range
    stop = {"why": "duration"}

    def on_signal(signum, frame):
        stop["why"] = "interrupted"

    previous = signal.signal(signal.SIGINT, on_signal)
    card = hil.HIL()
    card.open(board_type, board_identifier)
    analog_in = array.array("i", [GAUGE_CHANNEL])
    encoders = array.array("i", [ENCODER_CHANNEL])
    analog_out = array.array("i", [AMPLIFIER_CHANNEL])
    volts_in = array.array("d", [0.0])
    counts = array.array("i", [0])
    command = array.array("d", [0.0])
    log = {"t": [], "u": [], "encoder": [], "strain": []}
    task = None
    try:
        card.write_analog(analog_out, 1, command)
        card.set_encoder_counts(encoders, 1, counts)
        # If this loop stops reloading the watchdog, the card itself zeroes the amplifier.
        card.watchdog_set_analog_expiration_state(analog_out, 1, array.array("d", [0.0]))
        card.watchdog_start(watchdog_s)
        task = card.task_create_reader(int(math.ceil(0.1 * frequency)), analog_in, 1,
                                       encoders, 1, None, 0, None, 0)
        card.task_start(task, hil.Clock.HARDWARE_CLOCK_0, frequency, samples)
        for k in range(samples):
            if stop["why"] != "duration":
                break
            # Blocks until the card's clock has sampled: the rig is the clock.
            if card.task_read(task, 1, volts_in, counts, None, None) <= 0:
                stop["why"] = "the card stopped sampling"
                break
            t = k / frequency
            theta = encoder_sign * counts[0] * 2.0 * math.pi / counts_per_rev
            alpha = volts_in[0] * gauge_rad_per_v
            u = controller.step_measured(t, [theta, alpha])
            command[0] = max(-limit, min(limit, u))
            card.write_analog(analog_out, 1, command)
            if not card.watchdog_reload():
                stop["why"] = "the card's watchdog expired"
                break
            for key, v in (("t", t), ("u", command[0]), ("encoder", theta), ("strain", alpha)):
                log[key].append(v)
    finally:
        if task is not None:
            card.task_stop(task)
            card.task_delete(task)
        command[0] = 0.0
        card.write_analog(analog_out, 1, command)
        card.watchdog_stop()
        card.close()
        signal.signal(signal.SIGINT, previous)
    log["stop"] = stop["why"]
    return log


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scenario")
    p.add_argument("--board", default="q2_usb")
    p.add_argument("--board-id", default="0")
    p.add_argument("--gauge-rad-per-v", type=float, required=True)
    p.add_argument("--duration", type=float, default=5.0)
    a = p.parse_args()
    log = run(a.scenario, a.board, a.board_id, a.gauge_rad_per_v, a.duration)
    print(f"{len(log['t'])} samples; stopped: {log['stop']}; final theta = "
          f"{log['encoder'][-1] if log['encoder'] else float('nan'):.4f} rad")


if __name__ == "__main__":
    main()
