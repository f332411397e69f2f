"""The README's closed-loop example runs as printed and damps the sway."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path


def test_readme_sway_control_example_runs_and_damps():
    text = (Path(__file__).parent.parent / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    code = next(b for b in blocks if "SwayAxisLoop" in b)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {})
    sway, trolley = (float(v) for v in re.findall(r"[-+]\d+\.\d+", out.getvalue()))
    assert abs(sway) < 0.05 and abs(trolley) < 0.1
