import json
import subprocess
import sys

import pytest


def run(*args):
    return subprocess.run([sys.executable, "-m", "wgc", *args], capture_output=True, text=True,
                          timeout=120)


def test_design_json_contract():
    r = run("design", "--json", "--pd-omega-max", "15.8", "--center", "printed")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) >= {"plant", "pd", "pi"}
    assert set(out["plant"]) == {"num", "den"} and out["plant"]["den"][0] == 1.0
    assert set(out["pd"]) >= {"kf", "kd", "center", "omega_max", "points", "real_root_kf",
                              "stable", "spectral_abscissa"}
    assert set(out["pi"]) >= {"kp", "ki", "omega_max", "points", "stable", "spectral_abscissa",
                              "for_pd"}
    assert out["pd"]["kf"] == pytest.approx(-1703.4, abs=0.05)  # the paper's printed value
    assert out["pd"]["points"] == 316
    assert out["pi"]["for_pd"] == {"kf": out["pd"]["kf"], "kd": out["pd"]["kd"]}


def test_design_for_given_pd_gains():
    out = json.loads(run("design", "--json", "--kf", "-1703", "--kd", "-1421").stdout)
    assert out["pi"]["kp"] == pytest.approx(5205, rel=1e-3)
    assert out["pi"]["ki"] == pytest.approx(-20888, rel=1e-3)


def test_stability_json_and_gains_file(tmp_path):
    out = json.loads(run("stability", "--json", "--kf", "5797", "--kd", "-3000").stdout)
    assert set(out) == {"stable", "rhp_roots", "spectral_abscissa", "rightmost_roots",
                        "abscissa_certified"}  # the contract's keys, extended by one
    assert out["abscissa_certified"] is True
    assert out["stable"] is False and out["rhp_roots"] == 2
    f = tmp_path / "g.json"
    f.write_text(json.dumps([{"kf": 5797, "kd": -1421}, {"kf": -1703, "kd": -1421, "kp": 5205, "ki": -20888}]))
    out = json.loads(run("stability", "--json", "--gains-file", str(f)).stdout)
    assert [o["stable"] for o in out] == [True, True]


def test_human_readable_output():
    r = run("design")
    assert r.returncode == 0 and "stage 1 (PD)" in r.stdout and "stage 2 (PI)" in r.stdout


@pytest.mark.parametrize("args, name", [
    (["design", "--m1", "0"], "m1"), (["design", "--m2", "-5"], "m2"),
    (["design", "--k1", "nan"], "k1"), (["design", "--c1", "abc"], "c1"),
    (["design", "--pd-step", "0"], "pd_step"), (["design", "--pi-step", "-0.01"], "pi_step"),
    (["design", "--pd-omega-max", "0.001"], "pd_omega_max"),
    (["design", "--pd-step", "0.00001"], "pd_step"), (["design", "--tau", "-1"], "tau"),
    (["design", "--center", "x"], "center"), (["stability", "--kf", "1"], "kd"),
    (["stability", "--gains-file", "/nonexistent.json"], "gains-file"),
    (["bench", "--repeat", "0"], "repeat"), (["bench", "--repeat", "100000"], "repeat"),
])
def test_bad_input_exit_2_one_line(args, name):
    r = run(*args)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and name in lines[0]
