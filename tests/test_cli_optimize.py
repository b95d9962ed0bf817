"""``python -m wgc optimize``: the JSON contract, the text output, one-line errors."""

import json
import subprocess
import sys

import pytest


def run(*args):
    return subprocess.run([sys.executable, "-m", "wgc", "optimize", *args], capture_output=True,
                          text=True, timeout=120)


def test_json_contract():
    r = run("--json", "--maxiter", "3", "--seed", "1")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) >= {"kf", "kd", "kp", "ki", "stable", "spectral_abscissa", "rms",
                        "improvement_pct", "constraints", "iterations", "seconds", "start"}
    assert out["stable"] is True and out["feasible"] is True
    assert out["spectral_abscissa"] <= -0.5
    assert set(out["rms"]) == {"passive", "active"}
    assert set(out["improvement_pct"]) == {"body_displacement", "body_acceleration",
                                           "suspension_deflection", "tire_deflection"}
    assert out["improvement_pct"]["body_acceleration"] >= \
        out["start"]["improvement_pct"]["body_acceleration"]
    assert out["seed"] == 1 and out["tau"] == 0.1 and out["road_class"] == "C"


def test_options_reach_the_library():
    r = run("--json", "--maxiter", "2", "--tau", "0.12", "--road-class", "d", "--speed", "20",
            "--sigma-min", "0.3", "--force-limit", "2000", "--m1", "350")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert (out["tau"], out["road_class"], out["speed_mps"], out["sigma_min"],
            out["force_limit_n"]) == (0.12, "D", 20.0, 0.3, 2000.0)
    assert out["constraints"]["actuator_force_rms"]["limit"] == 2000.0
    assert out["constraints"]["spectral_abscissa"]["limit"] == -0.3


def test_human_readable_output():
    r = run("--maxiter", "2")
    assert r.returncode == 0, r.stderr
    assert "optimum  kf =" in r.stdout and "body_acceleration" in r.stdout
    assert "evaluations" in r.stdout


@pytest.mark.parametrize("args, name", [
    (["--sigma-min", "-1"], "sigma_min"), (["--sigma-min", "nan"], "sigma_min"),
    (["--speed", "0"], "speed"), (["--speed", "fast"], "speed"),
    (["--road-class", "Z"], "road_class"), (["--seed", "-1"], "seed"),
    (["--seed", "1.5"], "seed"), (["--force-limit", "0"], "force_limit"),
    (["--maxiter", "0"], "maxiter"), (["--maxiter", "x"], "maxiter"),
    (["--tau", "-0.1"], "tau"), (["--m1", "0"], "m1"),
])
def test_bad_input_exit_2_one_line(args, name):
    r = run(*args, "--json")
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and name in lines[0]
