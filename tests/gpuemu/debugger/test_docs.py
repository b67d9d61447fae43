"""The `gpuemu debug` sessions shown in docs/debugger.md are what the debugger prints."""
from __future__ import annotations

import os
import pathlib
import re
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).parents[3]
DOC = (ROOT / "docs" / "debugger.md").read_text()


def sessions():
    out = []
    for m in re.finditer(r"```\n(\$ printf .*?)```", DOC, re.S):
        lines = m.group(1).split("\n")
        k = 0
        while lines[k].rstrip().endswith("\\"):
            k += 1
        command = "\n".join(lines[:k + 1])[2:]
        if "gpuemu debug " in command:
            out.append((command, "\n".join(lines[k + 1:])))
    return out


@pytest.mark.parametrize("command, shown", sessions(), ids=lambda v: v[:40])
def test_documented_session_is_the_output(command, shown):
    cmd = command.replace("gpuemu debug ", f"{sys.executable} -m gpuemu.cli debug ", 1)
    r = subprocess.run(["bash", "-c", cmd], cwd=str(ROOT), capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=600)
    assert r.returncode == 0, r.stderr
    assert r.stdout == shown, "docs/debugger.md is out of date for: " + command[:80]


def test_the_documented_sessions_are_found():
    assert len(sessions()) >= 5
