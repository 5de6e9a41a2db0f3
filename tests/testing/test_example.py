"""The tutorial's (docs/tutorials/testing.md) "Testing your own scenes" example, run as a user's project runs it: copied
from the page (its single source) into a temporary directory outside the repository and run
by ``python -m pytest`` of this environment in a subprocess, where only the installed package
(and its pytest plugin, through the entry point) is there to help.

Three sessions: the first records the baseline (``--lammpsgran-update-baselines``), the
second compares with it and passes, the third runs a copy with a deliberately broken scene
(and a check expecting the wrong restitution) and must fail with the readable messages and
no traceback from inside lammpsgran.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.lammps, pytest.mark.slow]

PAGE = Path(__file__).resolve().parents[2] / "docs" / "tutorials" / "testing.md"


def example() -> str:
    text = PAGE.read_text()
    block = re.search(r"<!-- testing-example:begin -->\n```python\n(.*?)```\n"
                      r"<!-- testing-example:end -->", text, re.S)
    assert block, f"{PAGE.name} lost its testing-example block"
    return block.group(1)


def pytest_in(project: Path, *args) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTEST_", "PYTHONPATH"))}
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           *args], cwd=project, env=env,
                          capture_output=True, text=True, timeout=600)


def test_the_readme_example_passes_in_a_project_of_its_own(tmp_path):
    project = tmp_path / "myproject"
    (project / "tests").mkdir(parents=True)
    (project / "tests" / "test_hopper.py").write_text(example())
    first = pytest_in(project, "--lammpsgran-update-baselines", "tests")
    assert first.returncode == 0, first.stdout[-3000:] + first.stderr[-2000:]
    baseline = project / "tests" / "baselines" / "hopper.json"
    assert baseline.is_file()
    second = pytest_in(project, "tests")
    assert second.returncode == 0, second.stdout[-3000:] + second.stderr[-2000:]
    assert "5 passed" in second.stdout

    broken = example().replace('"kn": 3200.0', '"kn": -3200.0')
    assert broken != example()
    (project / "tests" / "test_hopper.py").write_text(broken)
    # and a check that fails on a valid run: the traceback stops at the user's line too
    (project / "tests" / "test_expect.py").write_text(
        "from lammpsgran.testing import assert_restitution\n"
        "def test_it(lammpsgran_run):\n"
        "    run = lammpsgran_run('two-disk', engine='numpy', overrides=['run.duration=0.06'])\n"
        "    assert_restitution(run, expected=0.5)\n")
    third = pytest_in(project, "tests")
    out = third.stdout
    assert third.returncode == 1, out[-3000:]
    assert "6 failed" in out
    assert "tests/test_expect.py:4: CheckFailed" in out and "expected 0.5 (given)" in out
    assert "CheckFailed: scene 'pair' is not valid: contact.kn = -3200.0: must be > 0" in out
    assert "scene 'hopper' is not valid: contact.kn = -3200.0" in out
    # the failure points at the user's line, never into lammpsgran's own code
    assert "lammpsgran/testing/" not in out and "site-packages" not in out, out[-3000:]
