import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from wgc import QuarterCar
from wgc.simulate import Gains, simulate

ROOT = Path(__file__).resolve().parents[1]
WGC = ["--kf", "-1703", "--kd", "-1421", "--kp", "5205", "--ki", "-20888"]   # NOTES: paper's WGC
KEYS = ["body_displacement", "body_acceleration", "suspension_deflection", "tire_deflection",
        "actuator_force"]


def _run(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "wgc", "simulate", *args], capture_output=True,
                          text=True, cwd=ROOT, env=env, timeout=120)


def test_json_contract_and_numbers():
    done = _run(*WGC, "--duration", "5", "--seed", "3", "--json")
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert list(out) == ["stable", "rms", "improvement_pct"]
    assert out["stable"] is True
    assert list(out["rms"]) == ["passive", "active"]
    assert list(out["rms"]["passive"]) == KEYS and list(out["rms"]["active"]) == KEYS
    assert list(out["improvement_pct"]) == KEYS[:4]           # no improvement for the force
    sim = simulate(QuarterCar(), Gains(-1703, -1421, 5205, -20888), duration_s=5.0, seed=3)
    assert out["rms"] == sim.rms
    assert out["improvement_pct"] == sim.improvement_pct


def test_model_and_road_flags_reach_the_library():
    args = ["--m1", "300", "--m2", "50", "--k1", "16000", "--k2", "180000", "--c1", "700",
            "--tau", "0.05", "--road-class", "d", "--speed", "20", "--duration", "3",
            "--dt", "5e-4", "--seed", "9"]
    done = _run(*WGC, *args, "--json")
    assert done.returncode == 0, done.stderr
    car = QuarterCar(m1=300, m2=50, k1=16000, k2=180000, c1=700)
    sim = simulate(car, Gains(-1703, -1421, 5205, -20888), tau=0.05, road_class="D",
                   speed_mps=20.0, duration_s=3.0, dt_s=5e-4, seed=9)
    out = json.loads(done.stdout)
    assert out["stable"] == sim.stable
    assert out["rms"]["passive"] == sim.rms["passive"]


def test_unstable_loop_reports_null_active():
    # NOTES (Stability): kf = 5797, kd = -3000 diverges at tau = 0.1
    done = _run("--kf", "5797", "--kd", "-3000", "--kp", "5205", "--ki", "-20888", "--duration", "2",
                "--json")
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert out["stable"] is False and out["rms"]["active"] is None and out["improvement_pct"] is None
    assert "NaN" not in done.stdout and "Infinity" not in done.stdout


def test_human_readable_table():
    done = _run(*WGC, "--duration", "2")
    assert done.returncode == 0, done.stderr
    assert "stable" in done.stdout
    for key in KEYS:
        assert key in done.stdout
    assert "%" in done.stdout


@pytest.mark.parametrize("args, flag", [
    (["--road-class", "Z"], "--road-class"), (["--duration", "400"], "--duration"),
    (["--tau", "0.1005"], "--tau"), (["--kf", "nan"], "--kf"), (["--dt", "1e-5"], "--dt"),
    (["--speed", "-1"], "--speed"), (["--seed", "x"], "--seed"), (["--m1", "0"], "--m1"),
    (["--duration", "250", "--dt", "1e-4"], "--duration"), (["--kp", "abc"], "--kp"),
])
def test_bad_value_exits_2_with_one_line_naming_it(args, flag):
    done = _run(*WGC, "--duration", "2", *args)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and flag in lines[0] and lines[0].startswith("error:")
    assert "Traceback" not in done.stderr and done.stdout == ""


def test_missing_gain_exits_2():
    done = _run("--kd", "1", "--kp", "1", "--ki", "1")
    assert done.returncode == 2 and "--kf" in done.stderr and "Traceback" not in done.stderr
