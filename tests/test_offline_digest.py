"""tools/offline_digest.py: a digest tells bit-equal runs from runs that differ in one bit."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

TOOL = Path(__file__).resolve().parents[1] / "tools" / "offline_digest.py"


@pytest.fixture(scope="module")
def digest_tool():
    spec = importlib.util.spec_from_file_location("offline_digest", TOOL)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@dataclasses.dataclass
class _Header:
    frame_id: str
    stamp_ns: int


@dataclasses.dataclass
class _Msg:
    header: _Header
    angle: float
    samples: np.ndarray


def _bytes(tool, msg) -> list[bytes]:
    out: list[bytes] = []
    tool._fields(msg, out)
    return out


def test_fields_differ_in_the_last_bit_and_not_otherwise(digest_tool):
    a = _Msg(_Header("crane", 5), 0.1, np.array([1.0, 2.0]))
    same = _Msg(_Header("crane", 5), 0.1, np.array([1.0, 2.0]))
    last_bit = _Msg(_Header("crane", 5), math.nextafter(0.1, 1.0), np.array([1.0, 2.0]))
    assert _bytes(digest_tool, a) == _bytes(digest_tool, same)
    assert _bytes(digest_tool, a) != _bytes(digest_tool, last_bit)
    zero = _Msg(_Header("crane", 5), 0.0, np.array([1.0]))
    minus_zero = _Msg(_Header("crane", 5), -0.0, np.array([1.0]))
    assert _bytes(digest_tool, zero) != _bytes(digest_tool, minus_zero)
    other_array = _Msg(_Header("crane", 5), 0.1, np.array([1.0, math.nextafter(2.0, 3.0)]))
    assert _bytes(digest_tool, a) != _bytes(digest_tool, other_array)


def test_an_unknown_field_type_is_an_error_not_a_silent_skip(digest_tool):
    with pytest.raises(TypeError, match="cannot digest a object"):
        digest_tool._fields(object(), [])


def test_compare_names_what_differs_and_exits_1(digest_tool, tmp_path, capsys):
    run = {
        "metrics": "m",
        "topics": {"/crane/sway_angle": "a", "/clock": "c"},
        "counts": {"/clock": 3},
    }
    changed = json.loads(json.dumps(run))
    changed["topics"]["/crane/sway_angle"] = "b"
    before, after = tmp_path / "before.json", tmp_path / "after.json"
    before.write_text(json.dumps({"paper-000/paper-000": run}))
    after.write_text(json.dumps({"paper-000/paper-000": changed}))
    assert digest_tool.main(["--compare", str(before), str(before)]) == 0
    assert "bit-equal" in capsys.readouterr().out
    assert digest_tool.main(["--compare", str(before), str(after)]) == 1
    out = capsys.readouterr().out
    assert "paper-000/paper-000: /crane/sway_angle differs" in out
    assert "/clock differs" not in out
