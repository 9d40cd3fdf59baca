"""A stand-in for `quanser.hardware` (Quanser's HIL Python API) with the call signatures
flexlink's bridge uses — `HIL.open`, `write_analog`, `set_encoder_counts`,
`watchdog_set_analog_expiration_state`, `watchdog_start`, `watchdog_reload`,
`watchdog_stop`, `task_create_reader`, `task_start`, `task_read`, `task_stop`,
`task_delete`, `close`, and `Clock.HARDWARE_CLOCK_0` — behind which flexlink's own plant
moves: each `task_read` is one period of the hardware clock under the voltage last
written, the encoder counts 4096 per turn and the gauge reads the tip's angle in volts.
It records every call, so a test can check the sequence. It is not Quanser's code and
does not pretend to be: the real API's behaviour on a card (timing, errors) is not
checked by it."""

import math

import numpy as np

import flexlink


class HILError(Exception):
    """The API's error type."""

    def get_error_message(self):
        return str(self)


class Clock:
    HARDWARE_CLOCK_0 = 0


class HIL:
    """One card, wired to a simulated Rotary Flexible Link (set `HIL.scenario` and
    `HIL.gauge_v_per_rad` before the bridge opens it)."""

    scenario = None
    gauge_v_per_rad = 22.0
    counts_per_rev = 4096
    #: After this many reads the card stops sampling (None: never), to test that path.
    stop_after = None
    #: The last card opened, for the test to inspect.
    last = None

    def __init__(self):
        self.calls = []
        self.volts_out = 0.0
        self.task = None
        self.reads = 0
        self.watchdog = None
        HIL.last = self

    def open(self, board_type, board_identifier):
        self.calls.append(("open", board_type, board_identifier))
        self.plant = flexlink.Plant.from_scenario(HIL.scenario)
        self.x = np.array(HIL.scenario.initial_state, dtype=float)
        self.offset = 0

    def close(self):
        self.calls.append(("close",))

    def write_analog(self, channels, num_channels, buffer):
        self.calls.append(("write_analog", float(buffer[0])))
        self.volts_out = float(buffer[0])

    def set_encoder_counts(self, channels, num_channels, buffer):
        self.calls.append(("set_encoder_counts", int(buffer[0])))
        self.offset = int(buffer[0]) - self._counts()

    def watchdog_set_analog_expiration_state(self, channels, num_channels, buffer):
        self.calls.append(("watchdog_set_analog_expiration_state", float(buffer[0])))

    def watchdog_start(self, timeout):
        self.calls.append(("watchdog_start", timeout))
        self.watchdog = timeout

    def watchdog_reload(self):
        return self.watchdog is not None

    def watchdog_stop(self):
        self.calls.append(("watchdog_stop",))
        self.watchdog = None

    def task_create_reader(self, samples_in_buffer, analog_channels, num_analog_channels,
                           encoder_channels, num_encoder_channels, digital_channels,
                           num_digital_channels, other_channels, num_other_channels):
        self.calls.append(("task_create_reader", num_analog_channels, num_encoder_channels))
        self.task = object()
        return self.task

    def task_start(self, task, clock, frequency, num_samples):
        if task is not self.task:
            raise HILError("task_start: not this card's task")
        self.calls.append(("task_start", clock, frequency, num_samples))
        self.period = 1.0 / frequency
        self.remaining = num_samples

    def task_read(self, task, num_samples, analog_buffer, encoder_buffer, digital_buffer,
                  other_buffer):
        if task is not self.task:
            raise HILError("task_read: not this card's task")
        if self.remaining <= 0 or (HIL.stop_after is not None and self.reads >= HIL.stop_after):
            return 0
        if self.reads > 0:
            self._advance(self.volts_out, self.period)
        self.reads += 1
        self.remaining -= 1
        encoder_buffer[0] = self._counts() + self.offset
        n = self.plant.n_states // 2
        tip = self.plant.tip_deflection(self.x)
        analog_buffer[0] = HIL.gauge_v_per_rad * tip / 0.419
        del n
        return 1

    def task_stop(self, task):
        self.calls.append(("task_stop",))

    def task_delete(self, task):
        self.calls.append(("task_delete",))
        self.task = None

    def _counts(self):
        return int(math.floor(self.x[0] / (2 * math.pi) * HIL.counts_per_rev + 0.5))

    def _advance(self, u, h):
        f = lambda x: np.asarray(self.plant.dynamics(x, u))
        k1 = f(self.x)
        k2 = f(self.x + 0.5 * h * k1)
        k3 = f(self.x + 0.5 * h * k2)
        k4 = f(self.x + h * k3)
        self.x = self.x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
