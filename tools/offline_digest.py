"""Digest every installed scenario's offline run, to show a change left the runs bit-equal.

    python tools/offline_digest.py OUT.json [--scenario NAME ...]
    python tools/offline_digest.py --compare BEFORE.json AFTER.json

Each scenario (and its baseline run, if it has one) runs through ``crane-offline``'s
``run_offline`` with a bag. The digest holds, per run, the SHA-256 of every topic's
messages (log time and every field's value to the bit, in file order; not the CDR bytes,
whose alignment padding is not initialised by the serializer), the message count per topic, and the
SHA-256 of the metrics and goal outcomes as strict JSON. Two checkouts that give the same
file ran bit-equal. The bag's metadata (scenario YAML, git revision) is left out: it names
the revision, which is what differs between the two.

Run it in each checkout's own venv (the packages are installed editable), e.g. a clone at
the old revision and this one, then ``--compare``; it exits 1 and names what differs.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import struct
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np


def _fields(value: Any, out: list[bytes]) -> None:
    """Append ``value``'s fields, recursively, as bytes that are equal iff bit-equal."""
    if isinstance(value, float):
        out.append(struct.pack("<d", value))
    elif isinstance(value, (bool, int, str)):
        out.append(repr(value).encode())
    elif isinstance(value, np.ndarray):
        out.append(value.dtype.str.encode() + value.tobytes())
    elif isinstance(value, (list, tuple)):
        out.append(b"[%d" % len(value))
        for v in value:
            _fields(v, out)
    elif dataclasses.is_dataclass(value):
        for f in dataclasses.fields(value):
            _fields(getattr(value, f.name), out)
    else:
        raise TypeError(f"cannot digest a {type(value).__name__}")


def _digest_run(scenario, files: list[Path], bag_dir: Path) -> dict:
    from crane_bringup.bag import read_messages
    from crane_bringup.metrics import to_json
    from crane_bringup.offline import run_offline

    result = run_offline(scenario, files, bag_dir)
    topics: dict[str, hashlib._Hash] = {}
    counts: dict[str, int] = {}
    for m in read_messages(bag_dir):
        h = topics.setdefault(m.topic, hashlib.sha256())
        h.update(m.log_time_ns.to_bytes(8, "little", signed=True))
        parts: list[bytes] = []
        _fields(m.msg, parts)
        for part in parts:
            h.update(len(part).to_bytes(4, "little"))
            h.update(part)
        counts[m.topic] = counts.get(m.topic, 0) + 1
    return {
        "metrics": hashlib.sha256(to_json(result).encode()).hexdigest(),
        "topics": {t: h.hexdigest() for t, h in sorted(topics.items())},
        "counts": dict(sorted(counts.items())),
    }


def digest(names: list[str]) -> dict[str, dict]:
    from crane_bringup import graph, paths
    from crane_bringup.scenario import load

    out: dict[str, dict] = {}
    with tempfile.TemporaryDirectory(prefix="crane-digest-") as work:
        for name in names:
            scenario = load(paths.scenario_path(name))
            runs = [scenario]
            if (baseline := scenario.baseline()) is not None:
                runs.append(baseline)
            for sc in runs:
                key = f"{name}/{sc.name}"
                (Path(work) / key).mkdir(parents=True)
                run_file = graph.write_run_params(Path(work) / key / "run.yaml", sc, lockstep=True)
                files = [paths.default_params_file(), run_file]
                out[key] = _digest_run(sc, files, Path(work) / key / "bag")
                print(f"{key}: {sum(out[key]['counts'].values())} messages", file=sys.stderr)
    return out


def compare(before: dict, after: dict) -> list[str]:
    """Every difference between two digests, as lines (empty when bit-equal)."""
    diffs = [f"{k}: only in one digest" for k in sorted(set(before) ^ set(after))]
    for key in sorted(set(before) & set(after)):
        a, b = before[key], after[key]
        if a["metrics"] != b["metrics"]:
            diffs.append(f"{key}: metrics differ")
        if a["counts"] != b["counts"]:
            diffs.append(f"{key}: message counts differ: {a['counts']} vs {b['counts']}")
        for topic in sorted(set(a["topics"]) | set(b["topics"])):
            if a["topics"].get(topic) != b["topics"].get(topic):
                diffs.append(f"{key}: {topic} differs")
    return diffs


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("out", nargs="?", type=Path, help="write the digest here (JSON)")
    p.add_argument("--scenario", action="append", help="only these (default: all installed)")
    p.add_argument("--compare", nargs=2, type=Path, metavar=("BEFORE", "AFTER"))
    args = p.parse_args(argv)
    if args.compare:
        before, after = (json.loads(f.read_text()) for f in args.compare)
        diffs = compare(before, after)
        for line in diffs:
            print(line)
        print(f"{len(before)} runs compared: " + ("bit-equal" if not diffs else "DIFFERENT"))
        return 1 if diffs else 0
    if args.out is None:
        p.error("give OUT.json or --compare BEFORE AFTER")
    from crane_bringup import paths

    names = args.scenario or sorted(
        f.stem for f in (paths.share_dir() / "scenarios").glob("*.yaml")
    )
    args.out.write_text(json.dumps(digest(names), indent=1, sort_keys=True) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
