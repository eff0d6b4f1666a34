"""The add-on tests' bpy sessions: a script run in a child Python (bpy is imported there,
never in the test process), which prints its findings as one line ``RESULT<json>``.

:func:`run_session` runs one and returns (that JSON, the finished process), failing the
test with the session's output when it exits badly or prints no result.
:data:`PANEL_RECORDER` is script text defining ``Layout``, a stand-in for a panel's
layout that records the labels and operators the panel draws and checks each operator
exists; :data:`OPERATOR_CALL` defines ``op(fn, **kw)``, an operator's result set sorted,
or ``["ERROR: ..."]`` where it reported an error.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest


def run_session(script: str, *args: object, cwd: Path, env: dict | None = None,
                timeout: float = 300) -> tuple[Any, subprocess.CompletedProcess]:
    """Run ``script`` with ``args`` in a child Python in ``cwd``; its RESULT and process."""
    proc = subprocess.run([sys.executable, "-c", script, *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, cwd=cwd, env=env)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT")]
    if proc.returncode != 0 or not lines:
        pytest.fail(f"Blender session failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n"
                    f"{proc.stderr[-4000:]}")
    return json.loads(lines[-1][len("RESULT"):]), proc


OPERATOR_CALL = r'''
def op(fn, **kw):
    try:
        return sorted(fn(**kw))
    except RuntimeError as exc:  # an operator that reports an error raises in bpy.ops
        return ["ERROR: " + str(exc)]
'''


PANEL_RECORDER = r'''
class Layout:
    """Records what the panel draws; checks each operator it names."""
    calls = []
    enabled = True
    def __getattr__(self, name):
        def call(*args, **kw):
            if name == "operator":
                assert hasattr(bpy.types, "RSL_BRIDGE_OT_" + args[0].split(".", 1)[1]), args[0]
                Layout.calls.append(["operator", args[0]])
            elif name == "label":
                Layout.calls.append(["label", kw.get("text", "")])
            return self
        return call
'''
