#!/usr/bin/env python3
"""Mutation run of the cores with mutmut (pinned in requirements.lock): `make mutation`.

mutmut 3 copies the code it mutates to ``mutants/`` beside its config and runs pytest
there, a trampoline in every mutated function picking the active mutant. It names a
mutant after the file's path relative to where it runs, and the trampoline only fires
when that name equals the function's ``__module__``; so it has to run from each package's
own project directory (``crane_sim/``, mutating ``crane_sim/crane_sim/``), one package at
a time. The packages are installed editable pointing at this working tree, which other
people edit while a run goes on: so everything runs on a snapshot (``git archive`` of one
revision) in ``build/mutation/src``, with ``PYTHONPATH`` naming the snapshot's packages
(it comes before the editable finders, and mutmut puts ``mutants/`` before it).

Only the cores are mutated (no ``*_node.py``, no rclpy glue, no crane_bringup), each
against its own package's unit tests (``-m "not integration"``, node tests left out).

    tools/mutation.py                          # all five packages, every mutant
    tools/mutation.py crane_shaper --sample 300 --seed 1
    tools/mutation.py --report-only            # rewrite the report from the last run

The report (text and JSON) goes to bench/results/mutation.{txt,json}: per package the
killed / survived / timeout / no-tests counts and the kill rate, and every survivor with
its diff, and the reason it is harmless where tools/mutation_survivors.json gives one.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import subprocess
import sys
import tarfile
import time
from collections import Counter
from io import BytesIO
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("crane_common", "crane_sim", "crane_shaper", "crane_trajectory", "crane_drive")
# Modules (paths from the package project dir) that are ROS glue, not cores: the nodes and
# crane_common's rclpy helpers. Their tests spin real nodes, so they are neither mutated nor run.
EXCLUDED_MODULES = ("*_node.py", "crane_common/ros.py")
# Unit tests that exercise only the excluded modules (collection would import rclpy).
EXCLUDED_TESTS = {"crane_common": ("test_diagnostics.py", "test_writer_guard.py")}
SURVIVOR_NOTES = ROOT / "tools" / "mutation_survivors.json"
# mutmut's verdicts, grouped: a timeout is a mutant the tests stopped (an endless loop).
DETECTED = ("killed", "timeout", "caught by type check")


def run(cmd: list[str], **kwargs: Any) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, check=True, text=True, **kwargs)


def snapshot(work: Path, rev: str) -> str:
    """Extract the tracked files of ``rev`` into ``work/src``; return the full commit id."""
    commit = run(["git", "rev-parse", rev], cwd=ROOT, capture_output=True).stdout.strip()
    src = work / "src"
    if src.exists():
        shutil.rmtree(src)
    src.mkdir(parents=True)
    # git archive, not the working tree: the result belongs to one revision, whatever
    # others have half-edited meanwhile.
    tar = subprocess.run(
        ["git", "archive", commit], cwd=ROOT, check=True, capture_output=True
    ).stdout
    with tarfile.open(fileobj=BytesIO(tar)) as archive:
        archive.extractall(src, filter="data")
    (work / "revision").write_text(commit + "\n")
    return commit


# Appended to the snapshot's conftest: doctest.testmod(module) would also run the docstring
# of every mutant copy mutmut writes beside a function (x_f__mutmut_1, ...), thousands of
# times the examples (a test_docstring_examples then timed out); keep the real functions'.
DOCTEST_FILTER = """

# --- added by tools/mutation.py (the mutation snapshot only) ---
import doctest as _doctest  # noqa: E402

from mutmut.utils.format_utils import is_mutmut_generated_name as _generated  # noqa: E402

_find = _doctest.DocTestFinder.find


def _find_real(self, *args, **kwargs):
    found = _find(self, *args, **kwargs)
    return [t for t in found if not any(_generated(part) for part in t.name.split("."))]


_doctest.DocTestFinder.find = _find_real
"""


def configure(src: Path, package: str) -> Path:
    """Write the package's mutmut config (pyproject [tool.mutmut]) into the snapshot."""
    project = src / package
    ignores = [f"--ignore=test/{p.name}" for p in sorted(project.glob("test/test_*_node.py"))]
    ignores += [f"--ignore=test/{name}" for name in EXCLUDED_TESTS.get(package, ())]
    # The root conftest (ROS domain, fixtures) and pytest.ini (markers, timeout) apply to
    # every package's tests; mutmut runs pytest inside mutants/, so they go there too.
    shutil.copy2(src / "conftest.py", project / "conftest.py")
    with (project / "conftest.py").open("a") as conftest:
        conftest.write(DOCTEST_FILTER)
    ini = [
        "testpaths = test" if line.startswith("testpaths") else line
        for line in (src / "pytest.ini").read_text().splitlines()
    ]
    (project / "pytest.ini").write_text("\n".join(ini) + "\n")
    selection = ["test", "-m", "not integration", *ignores]
    config = {
        "source_paths": [package],
        "do_not_mutate": list(EXCLUDED_MODULES),
        "also_copy": ["conftest.py", "pytest.ini"],
        "pytest_add_cli_args_test_selection": selection,
        # No .pytest_cache in the snapshot, and no plugin of the lock reorders tests.
        "pytest_add_cli_args": ["-p", "no:cacheprovider"],
    }
    lines = ["", "[tool.mutmut]"] + [
        f"{key} = {json.dumps(value)}" for key, value in config.items()
    ]
    with (project / "pyproject.toml").open("a") as pyproject:
        pyproject.write("\n".join(lines) + "\n")
    return project


def environment(src: Path) -> dict[str, str]:
    env = dict(os.environ)
    # The snapshot's packages before the editable installs (which point at the working tree).
    env["PYTHONPATH"] = os.pathsep.join(str(src / p) for p in (*PACKAGES, "crane_bringup"))
    env.pop("MUTANT_UNDER_TEST", None)
    return env


GENERATE = """
from mutmut.__main__ import *  # the first half of `mutmut run` (3.10.0): make the mutants
config(); os.makedirs(get_mutants_dir(), exist_ok=True)
copy_src_dir(); copy_also_copy_files(); setup_source_paths(); create_mutants({children})
"""


def mutant_names(project: Path) -> list[str]:
    names: list[str] = []
    for meta in sorted((project / "mutants").rglob("*.py.meta")):
        names += json.loads(meta.read_text())["exit_code_by_key"]
    return sorted(names)


def mutate(
    project: Path,
    env: dict[str, str],
    sample: int | None,
    seed: int,
    children: int,
    only: list[str] | None = None,
) -> dict:
    """Run mutmut in ``project``: every mutant, a seeded sample of ``sample`` of them, or
    the ``only`` ones."""
    mutmut = str(Path(sys.executable).parent / "mutmut")
    if (project / "mutants").exists():
        shutil.rmtree(project / "mutants")
    log = (project.parent.parent / f"{project.name}.log").open("w")
    start = time.monotonic()
    run(
        [sys.executable, "-c", GENERATE.format(children=children)],
        cwd=project,
        env=env,
        stdout=log,
        stderr=log,
    )
    names = mutant_names(project)
    chosen = (
        sorted(random.Random(seed).sample(names, sample)) if sample and sample < len(names) else []
    )
    if only is not None:
        if missing := set(only) - set(names):
            sys.exit(f"{project.name}: mutants of the last run no longer exist: {sorted(missing)}")
        chosen = sorted(only)
    # What --collect needs to report a run stopped before its end.
    sidecar = {"generated": len(names), "sample": chosen, "seed": seed, "wall_start": time.time()}
    (project.parent.parent / f"{project.name}.run.json").write_text(json.dumps(sidecar))
    # With no names mutmut runs them all; with names only those (stats cover all tests).
    cmd = [mutmut, "run", "--max-children", str(children), *chosen]
    result = subprocess.run(cmd, cwd=project, env=env, stdout=log, stderr=log, text=True)
    log.close()
    if result.returncode != 0:
        sys.exit(f"mutmut failed in {project} (exit {result.returncode}); see {log.name}")
    return {
        "seconds": round(time.monotonic() - start, 1),
        "generated": len(names),
        "sample": chosen,
    }


DUMP = """
import json, sys
from pathlib import Path
from mutmut.mutation.data import SourceFileMutationData
from mutmut.mutation.diff_apply import get_diff_for_mutant
from mutmut.stats import status_by_exit_code
from mutmut.utils.file_utils import walk_mutatable_files
out = {}
for path in walk_mutatable_files():
    m = SourceFileMutationData(path=path); m.load()
    for key, code in m.exit_code_by_key.items():
        status = status_by_exit_code[code]
        shown = status not in ("killed", "not checked")
        diff = get_diff_for_mutant(key, path=path) if shown else ""
        out[key] = {"file": str(path), "status": status, "diff": diff}
json.dump(out, sys.stdout)
"""


def collect(project: Path, env: dict[str, str], sample: list[str]) -> dict:
    out = run([sys.executable, "-c", DUMP], cwd=project, env=env, capture_output=True).stdout
    mutants: dict = json.loads(out)
    if sample:
        mutants = {k: v for k, v in mutants.items() if k in set(sample)}
    # A run stopped early (--collect) leaves some unchecked: they count nowhere.
    unchecked = sum(v["status"] == "not checked" for v in mutants.values())
    mutants = {k: v for k, v in mutants.items() if v["status"] != "not checked"}
    counts = Counter(v["status"] for v in mutants.values())
    total = sum(counts.values())
    detected = sum(counts[s] for s in DETECTED)
    survivors = {k: v for k, v in sorted(mutants.items()) if v["status"] not in DETECTED}
    return {
        "counts": dict(sorted(counts.items())),
        "total": total,
        "detected": detected,
        "kill_rate": round(detected / total, 4) if total else None,
        "survivors": survivors,
        "unchecked": unchecked,
    }


def merge_rerun(last: dict, rerun: dict) -> dict:
    """The last run's verdicts with its not-killed mutants replaced by their rerun's.

    Only valid on unchanged source (the caller checks): a test added since can kill a
    mutant, never revive one, so the mutants killed last time stay killed.
    """
    counts = Counter(last["counts"])
    for name, s in last["survivors"].items():
        counts[s["status"]] -= 1
        counts[rerun["survivors"].get(name, {"status": "killed"})["status"]] += 1
    counts = Counter({k: v for k, v in counts.items() if v})
    detected = sum(counts[s] for s in DETECTED)
    total = sum(counts.values())
    return {
        "counts": dict(sorted(counts.items())),
        "total": total,
        "detected": detected,
        "kill_rate": round(detected / total, 4) if total else None,
        "survivors": rerun["survivors"],
    }


def added_line(diff: str) -> str:
    """The mutated line(s) of a diff, to check a survivor note still fits its mutant."""
    return "\n".join(
        line[1:].strip()
        for line in diff.splitlines()
        if line.startswith("+") and not line.startswith("+++")
    )


def write_report(results: dict, out: Path) -> None:
    notes: dict = json.loads(SURVIVOR_NOTES.read_text()) if SURVIVOR_NOTES.exists() else {}
    out.mkdir(parents=True, exist_ok=True)
    text = [
        "Mutation run of the cores (tools/mutation.py, mutmut 3.10.0)",
        "kill rate = (killed + timeout) / mutants run; 'no tests' (no unit test reaches the",
        "function) and 'survived' both count against it.",
        "",
    ]
    for package, r in results["packages"].items():
        text.append(
            f"{package:18} revision {r['revision'][:12]}, started {r['started']},"
            f" {r['seconds']:.0f} s"
        )
        if "tests_revision" in r:
            text.append(
                f"{'':18} its {r['rerun']} not killed run again with the tests of"
                f" {r['tests_revision'][:12]} ({r['rerun_started']}; source unchanged)"
            )
    text += [
        "",
        f"{'package':18} {'killed':>7} {'timeout':>7} {'survived':>8} {'no tests':>8} {'other':>5}"
        f" {'run':>6} {'of':>6} {'rate':>7}",
    ]
    for package, r in results["packages"].items():
        c = Counter(r["counts"])
        other = r["total"] - c["killed"] - c["timeout"] - c["survived"] - c["no tests"]
        rate = f"{100 * r['kill_rate']:.1f}%" if r["kill_rate"] is not None else "-"
        text.append(
            f"{package:18} {c['killed']:7} {c['timeout']:7} {c['survived']:8}"
            f" {c['no tests']:8} {other:5} {r['total']:6} {r['generated']:6} {rate:>7}"
        )
        if r.get("unchecked"):
            text.append(f"{'':18} (stopped early: {r['unchecked']} chosen mutants not run)")
        if r["sample"]:
            text.append(f"{'':18} (a seeded sample: seed {r['seed']}, {len(r['sample'])} mutants)")
    for package, r in results["packages"].items():
        text += ["", f"== {package}: {len(r['survivors'])} not killed"]
        for name, s in r["survivors"].items():
            note = notes.get(name)
            if note and note.get("line") == added_line(s["diff"]):
                reason = note["reason"]
            elif note:
                reason = "UNEXPLAINED (the note was written for another mutation of this name)"
            else:
                reason = "UNEXPLAINED"
            s["reason"] = reason
            text += ["", f"-- {name} [{s['status']}]: {reason}", s["diff"]]
    (out / "mutation.txt").write_text("\n".join(text) + "\n")
    (out / "mutation.json").write_text(json.dumps(results, indent=1) + "\n")
    survivors_at = next((i for i, line in enumerate(text) if line.startswith("== ")), len(text))
    print("\n".join(text[:survivors_at]))
    print(f"report: {out / 'mutation.txt'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("packages", nargs="*", help=f"default: all of {', '.join(PACKAGES)}")
    parser.add_argument("--rev", default="HEAD", help="revision to mutate (default HEAD)")
    parser.add_argument("--sample", type=int, help="run only N mutants per package (seeded)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-children", type=int, default=2)
    parser.add_argument("--work", type=Path, default=ROOT / "build" / "mutation")
    parser.add_argument("--out", type=Path, default=ROOT / "bench" / "results")
    parser.add_argument("--report-only", action="store_true", help="re-read the last run's results")
    parser.add_argument(
        "--merge",
        type=Path,
        nargs="*",
        default=[],
        metavar="WORK",
        help="with --report-only: add the packages of runs made with another --work",
    )
    parser.add_argument("--fresh", action="store_true", help="forget other packages' results")
    parser.add_argument(
        "--collect", action="store_true", help="report the verdicts so far of a stopped run"
    )
    parser.add_argument(
        "--rerun-survivors",
        action="store_true",
        help="run only the last run's not-killed mutants again (the package's source must be "
        "unchanged since), e.g. after adding tests; the others keep their verdicts",
    )
    args = parser.parse_args()
    packages = args.packages or list(PACKAGES)
    if unknown := set(packages) - set(PACKAGES):
        parser.error(f"not a core package: {', '.join(sorted(unknown))}")
    args.work.mkdir(parents=True, exist_ok=True)
    state_file = args.work / "results.json"
    if args.report_only:
        results = json.loads(state_file.read_text()) if state_file.exists() else {"packages": {}}
        # Runs made side by side in other work dirs (--work) join this report.
        for other in args.merge:
            results["packages"].update(json.loads((other / "results.json").read_text())["packages"])
        results["packages"] = {
            p: results["packages"][p] for p in PACKAGES if p in results["packages"]
        }
        state_file.write_text(json.dumps(results))
        write_report(results, args.out)
        return
    if args.collect:
        # The verdicts so far of a run that was stopped (or is still going), from its
        # mutants/ directory; its log names the mutants it was given.
        results = json.loads(state_file.read_text())
        for package in packages:
            project = args.work / "src" / package
            info = json.loads((args.work / f"{package}.run.json").read_text())
            start = info.pop("wall_start")
            info.update(
                revision=(args.work / "revision").read_text().strip(),
                started=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(start)),
                seconds=round(time.time() - start, 1),
            )
            rest = collect(project, environment(args.work / "src"), info["sample"])
            results["packages"][package] = {**info, **rest}
        state_file.write_text(json.dumps(results))
        write_report(results, args.out)
        return
    revision = snapshot(args.work, args.rev)
    results: dict = {"packages": {}}
    last_runs: dict = json.loads(state_file.read_text())["packages"] if state_file.exists() else {}
    # A run of some packages keeps the others' last results (each names its revision).
    if not args.fresh:
        results["packages"] = {p: r for p, r in last_runs.items() if p not in packages}
    src = args.work / "src"
    env = environment(src)
    for package in packages:
        print(f"== {package}", flush=True)
        project = configure(src, package)
        started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
        last = last_runs.get(package) if args.rerun_survivors else None
        if last is None:
            info = mutate(project, env, args.sample, args.seed, args.max_children)
            info.update(revision=revision, started=started, seed=args.seed)
            results["packages"][package] = {**info, **collect(project, env, info["sample"])}
        else:
            source = f"{package}/{package}"
            diff = ["git", "diff", "--quiet", last["revision"], revision, "--", source]
            if subprocess.run(diff, cwd=ROOT).returncode != 0:
                sys.exit(f"{source} changed since {last['revision'][:12]}: run it afresh")
            names = sorted(last["survivors"])
            info = mutate(project, env, None, last["seed"], args.max_children, only=names)
            merged = merge_rerun(last, collect(project, env, names))
            tests_at = {"tests_revision": revision, "rerun": len(names), "rerun_started": started}
            results["packages"][package] = {**last, **merged, **tests_at}
            results["packages"][package]["seconds"] = last["seconds"] + info["seconds"]
        state_file.write_text(json.dumps(results))
    write_report(results, args.out)


if __name__ == "__main__":
    main()
