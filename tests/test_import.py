import subprocess
import sys


def test_wgc_imports_without_dash_plotly_flask():
    code = ("import sys, wgc, wgc.design, wgc.stability, wgc.__main__\n"
            "import importlib, pkgutil\n"
            "for m in pkgutil.iter_modules(wgc.__path__):\n"
            "    importlib.import_module('wgc.' + m.name)\n"
            "bad = [m for m in ('dash', 'plotly', 'flask') if m in sys.modules]\n"
            "print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
