"""Validation always ends at the Python door (issue 38): every numeric key of every shipped
scenario set to ±1e-300, ±1e300, ±f64::MAX and 5e-324 through `Scenario.set` comes back
within the time limit, as a `ValueError` that names the key or a scenario that steps its
controller. The sweep runs in a child process, so that a hang fails the test (it is killed
at the limit) instead of hanging the suite; validation releases the GIL and Ctrl-C
interrupts it."""

import json
import subprocess
import sys
import textwrap

from conftest import REPO

VALUES = [1e-300, -1e-300, 1e300, -1e300, sys.float_info.max, -sys.float_info.max, 5e-324]
LIMIT_S = 5.0  # per case, as the Rust doors' tests

SWEEP = textwrap.dedent(
    """
    import json, pathlib, re, sys, time, tomllib
    import flexlink

    REPO = pathlib.Path(sys.argv[1])
    VALUES = json.loads(sys.argv[2])
    LIMIT_S = float(sys.argv[3])
    PROBE = "zzz_not_a_key"

    def accepted(scn, path):
        key = f"{path}.{PROBE}" if path else PROBE
        try:
            scn.set(key, 1)
        except ValueError as e:
            m = re.search(r"unknown field `%s`, expected (?:one of )?(.*)" % PROBE, str(e))
            if m:
                return [k.strip().strip("`") for k in m.group(1).splitlines()[0].replace(" or ", ", ").split(",") if k.strip()]
        return []

    def numeric(scn, key):
        try:
            scn.set(key, 1.5)
            return True
        except ValueError as e:
            return not ("invalid type" in str(e) or "expected a table" in str(e))

    def tables(t, prefix=""):
        for k, v in t.items():
            if isinstance(v, dict):
                path = f"{prefix}.{k}" if prefix else k
                yield path
                yield from tables(v, path)

    def numbers(t, prefix=""):
        for k, v in t.items():
            path = f"{prefix}.{k}" if prefix else k
            if isinstance(v, float):
                yield path
            elif isinstance(v, dict):
                yield from numbers(v, path)

    files = sorted((REPO / "scenarios").glob("*.toml")) + [REPO / "scenarios/compare/base.toml"]
    failures, refused, stepped = [], 0, 0
    for f in files:
        text = f.read_text()
        table = tomllib.loads(text)
        scn = flexlink.Scenario.from_toml(text)
        keys = set(numbers(table))
        for path in [""] + list(tables(table)):
            for k in accepted(scn, path):
                full = f"{path}.{k}" if path else k
                node = table
                for part in full.split("."):
                    node = node.get(part) if isinstance(node, dict) else None
                if not isinstance(node, dict) and numeric(scn, full):
                    keys.add(full)
        for key in sorted(keys):
            for value in VALUES:
                what = f"{f.name} {key} = {value!r}"
                start = time.monotonic()
                try:
                    s = scn.set(key, value)
                    c = flexlink.Controller.from_scenario(s)
                    try:
                        c.step_measured(0.0, [0.0] * len(c.measurement_names))
                    except flexlink.RunError:
                        pass  # a hostile scenario may fail its step, with an error
                    stepped += 1
                except ValueError as e:
                    refused += 1
                    first, last = key.split(".")[0], key.split(".")[-1]
                    if key not in str(e) and not (first in str(e) and last in str(e)):
                        failures.append(f"{what}: the refusal does not name it: {e}")
                elapsed = time.monotonic() - start
                if elapsed > LIMIT_S:
                    failures.append(f"{what}: took {elapsed:.1f} s")
    print(json.dumps({"failures": failures, "refused": refused, "stepped": stepped}))
    """
)


def test_every_hostile_value_is_refused_by_name_or_steps_within_the_limit():
    # 15 scenarios x ~28 keys x 7 values, each well under a millisecond to validate.
    done = subprocess.run(
        [sys.executable, "-c", SWEEP, str(REPO), json.dumps(VALUES), str(LIMIT_S)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-4000:]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["failures"] == [], "\n".join(report["failures"][:50])
    assert report["refused"] > 500 and report["stepped"] > 500, report


def test_the_issues_reproducers_are_refused_by_their_key():
    import flexlink

    scn = flexlink.Scenario.from_toml(REPO / "scenarios" / "quanser_rfl.toml")
    for key, value in [
        ("actuator.resistance_ohm", 1e-300),
        ("plant.viscous_friction", 1e300),
        ("sensors.strain.gain", -1e308),
        ("plant.beam.ei", 1e300),
    ]:
        try:
            scn.set(key, value)
        except ValueError as e:
            assert str(e).startswith(f"invalid scenario field `{key}`"), e
        else:
            raise AssertionError(f"{key} = {value} was accepted")


def test_arguments_are_named_in_type_errors():
    import pytest

    import flexlink

    scn = flexlink.Scenario.from_toml(REPO / "scenarios" / "quanser_rfl.toml")
    c = flexlink.Controller.from_scenario(scn)
    with pytest.raises(TypeError, match="`t`"):
        c.step_measured("0", [0.0, 0.0])
    with pytest.raises(TypeError, match="`t`"):
        c.step(None, [0.0] * 4)
    # A lone surrogate is a str that is not Unicode text: the position is named.
    with pytest.raises(ValueError, match="position 9"):
        flexlink.Scenario.from_toml('name = "a\ud800"\n')
