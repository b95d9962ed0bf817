import json
import subprocess
import sys

import pytest

from wgc.__main__ import main


def run(*args):
    return subprocess.run([sys.executable, "-m", "wgc", *args], capture_output=True, text=True,
                          timeout=120)


def test_sweep_json_contract():
    r = run("sweep", "--tau-min", "0.08", "--tau-max", "0.12", "--steps", "3", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert isinstance(out, list) and [p["tau"] for p in out] == [0.08, 0.1, 0.12]
    for p in out:
        assert set(p) >= {"tau", "pd", "pi", "spectral_abscissa", "improvement_pct", "stable", "reason"}
    assert out[0]["reason"] == "not stabilising" and out[0]["improvement_pct"] is None
    assert set(out[1]["pd"]) == {"kf", "kd"} and set(out[1]["pi"]) == {"kp", "ki"}
    assert set(out[1]["improvement_pct"]) == {"body_displacement", "body_acceleration",
                                             "suspension_deflection", "tire_deflection"}
    assert out[1]["stable"] and out[1]["spectral_abscissa"] < 0


def test_delay_margin_of_the_paper_gains():
    r = run("delay-margin", "--kf", "-1703", "--kd", "-1421", "--kp", "5205", "--ki", "-20888", "--json")
    assert r.returncode == 0, r.stderr
    low, high = json.loads(r.stdout)["stable_tau_interval_s"]
    assert low < 0.1 < high
    assert (low, high) == pytest.approx((0.074423, 0.114713), abs=1e-6)  # tests/test_sweep.py


@pytest.mark.parametrize("args, name", [
    (("sweep", "--steps", "0"), "steps"),
    (("sweep", "--steps", "two"), "--steps"),
    (("sweep", "--tau-min", "0.2", "--tau-max", "0.1"), "tau_max"),
    (("sweep", "--speed", "nan"), "speed_mps"),
    (("delay-margin", "--kf", "-1703", "--kd", "-1421", "--kp", "5205", "--ki", "-20888",
      "--tau", "0.05"), "tau"),
    (("delay-margin", "--kf", "-1703"), "--kd"),
])
def test_bad_input_is_one_line_and_exit_2(args, name, capsys):
    try:
        code = main(list(args))
    except SystemExit as e:  # argparse's own errors
        code = e.code
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and name in lines[0]


def test_bad_input_from_the_shell_has_no_traceback():
    r = run("sweep", "--tau-max", "9")
    assert r.returncode == 2 and r.stdout == "" and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines() == ["error: tau_max: must be between 0 and 2 s, got 9"]
