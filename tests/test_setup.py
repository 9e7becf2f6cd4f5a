"""The set-up that `make demo` and `make test` run (issue 8: no wall of pip warnings)."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PIP_INSTALL = ROOT / "tools" / "pip-install"


def _run(tmp_path, *args):
    conf = tmp_path / "pip.conf"
    # a pip configuration naming a local index that does not exist, as on some machines
    conf.write_text("[global]\nextra-index-url = file:///nonexistent-synchrosim-index/simple\n"
                    "disable-pip-version-check = true\n")
    env = dict(os.environ, PIP_CONFIG_FILE=str(conf), PIP_NO_INPUT="1")
    return subprocess.run([str(PIP_INSTALL), sys.executable, "--dry-run", "--no-deps", "--quiet", *args],
                          capture_output=True, text=True, env=env, timeout=300)


def test_makefile_installs_through_the_filter():
    text = (ROOT / "Makefile").read_text()
    assert "-m pip install" not in text
    assert text.count("tools/pip-install $(PY)") == 2


def test_missing_index_warnings_are_not_printed(tmp_path):
    r = _run(tmp_path, "six")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "is ignored: it is neither a file nor a directory" not in r.stdout + r.stderr


def test_pip_errors_stay_visible_and_fail(tmp_path):
    r = _run(tmp_path, "synchrosim-no-such-package-xyz==9.9.9")
    assert r.returncode != 0
    assert "synchrosim-no-such-package-xyz" in r.stdout + r.stderr
