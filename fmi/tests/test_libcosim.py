"""A second importer beside FMPy: OSP's libcosim (`libcosimpy` from PyPI) connects the
plant and the controller unit, as an engineering co-simulation would, and runs them."""

import math
import os

import pytest

# CI installs it (.ci/run): there a missing importer is a failure, not a skip.
if not os.environ.get("CI"):
    pytest.importorskip("libcosimpy")

from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402

NS = 1_000_000_000


def test_libcosim_runs_the_two_units_to_the_setpoint(units):
    plant_fmu, controller_fmu = units
    execution = CosimExecution.from_step_size(step_size=NS // 1000)  # step_s = 1 ms
    plant = execution.add_local_slave(CosimLocalSlave(fmu_path=plant_fmu, instance_name="plant"))
    ctrl = execution.add_local_slave(
        CosimLocalSlave(fmu_path=controller_fmu, instance_name="controller"))

    def refs(index):
        return {v.name.decode(): v.reference for v in execution.slave_variables(index)}

    rp, rc = refs(plant), refs(ctrl)
    for name in ["theta", "q", "theta_dot", "q_dot"]:
        execution.connect_real_variables(plant, rp[name], ctrl, rc[name])
    execution.connect_real_variables(ctrl, rc["u"], plant, rp["tau"])
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    assert execution.simulate_until(target_time=3 * NS)
    theta = observer.last_real_values(plant, [rp["theta"]])[0]
    u = observer.last_real_values(ctrl, [rc["u"]])[0]
    assert math.isfinite(theta) and math.isfinite(u)
    # libcosim applies the command one step late (a fixed-step Jacobi master); the loop
    # still settles within Table 3's 5 % band around pi/2 by 3 s (it does by 2.22 s in
    # `flexlink run`).
    assert abs(theta - math.pi / 2) < 0.05 * math.pi / 2, theta
