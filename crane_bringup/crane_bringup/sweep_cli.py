"""crane-sweep: run a scenario over an envelope of settings, in parallel, and report it.

    crane-sweep [SCENARIO] [--campaign FILE] --vary NAME=VALUES ... [--sample lhs:N]
                [--seed S] [--seeds K] [--workers N | --scheduler ADDRESS] --out DIR
                [--resume]
    crane-sweep report DIR

VALUES is a list (``zv,zvd,ei``), a range ``lo:hi:n`` (n values), or with ``--sample lhs:N``
bounds ``lo:hi`` for a Latin hypercube of N points. See :mod:`crane_bringup.sweep`.
Exit codes: 0 done (failed cases are rows, not a failed campaign), 2 bad arguments or
campaign, 130 interrupted (every finished case is on disk; ``--resume`` finishes it).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import yaml

from crane_bringup import paths
from crane_bringup.scenario import ScenarioError, load
from crane_bringup.sweep import (
    METRICS,
    SweepError,
    check_campaign,
    load_table,
    parse_vary,
    plan_cases,
    run_campaign,
)

SUMMARY_ROWS = 15
SUMMARY_METRICS = ("residual_sway_rad", "peak_sway_rad", "settling_time_s", "arrival_error_m")


def parse_args(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="crane-sweep",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", nargs="?", help="installed scenario name or a YAML file")
    p.add_argument(
        "--campaign",
        metavar="FILE",
        help="an installed campaign (crane_bringup/campaigns: shaper-rope-error, "
        "wind-rope-payload) or a campaign file (scenario, vary, sample, seed, seeds); a "
        "--vary of the same NAME replaces the file's",
    )
    p.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="NAME=VALUES",
        help="a setting and its values (repeat for each setting)",
    )
    p.add_argument("--sample", metavar="lhs:N", help="a Latin hypercube of N points")
    p.add_argument("--seed", type=int, default=0, help="the hypercube's seed (default 0)")
    p.add_argument(
        "--seeds",
        type=int,
        default=None,
        metavar="K",
        help="repeat each case with wind and sensor seeds 1..K (default: the scenario's own)",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=int, metavar="N", help="local worker processes (default: one per core)"
    )
    where.add_argument(
        "--scheduler", metavar="ADDRESS", help="a Dask scheduler, e.g. tcp://host:8786"
    )
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="campaign directory")
    p.add_argument("--resume", action="store_true", help="run only the cases not in DIR yet")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p.parse_args(argv)


def _campaign(args: argparse.Namespace) -> dict[str, Any]:
    """The campaign: the file's, with the command line's scenario, --vary and options over it."""
    spec: dict[str, Any] = {}
    if args.campaign is not None:
        try:
            spec = yaml.safe_load(paths.campaign_path(args.campaign).read_text()) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise SweepError(f"--campaign {args.campaign}: {exc}") from None
        allowed = {"scenario", "description", "vary", "sample", "seed", "seeds"}
        if not isinstance(spec, dict) or set(spec) - allowed:
            unknown = set(spec) - allowed if isinstance(spec, dict) else {"(not a mapping)"}
            raise SweepError(
                f"{args.campaign}: unknown key(s) {', '.join(sorted(unknown))}; "
                f"allowed: {', '.join(sorted(allowed))}"
            )
    scenario = args.scenario or spec.get("scenario")
    if not scenario:
        raise SweepError("no scenario: give SCENARIO or a --campaign file naming one")
    # the command line's --vary replaces the file's for the same NAME (a smaller campaign)
    given = {v.partition("=")[0].strip() for v in args.vary}
    kept = [str(v) for v in spec.get("vary", []) if str(v).partition("=")[0].strip() not in given]
    vary = kept + list(args.vary)
    if not vary:
        raise SweepError("nothing to vary: give --vary NAME=VALUES")
    sample = args.sample or spec.get("sample")
    lhs = None
    if sample:
        kind, _, n = str(sample).partition(":")
        if kind != "lhs" or not n.isdigit() or int(n) < 1:
            raise SweepError(f"--sample {sample}: expected lhs:N with N >= 1")
        lhs = int(n)
    seeds = args.seeds if args.seeds is not None else int(spec.get("seeds", 1))
    if seeds < 1:
        raise SweepError(f"--seeds {seeds}: must be >= 1")
    seed = args.seed if args.seed else int(spec.get("seed", 0))
    return {
        "scenario": str(scenario),
        "description": spec.get("description", ""),
        "vary": vary,
        "sample": f"lhs:{lhs}" if lhs else None,
        "seed": seed,
        "seeds": seeds,
    }


def summary(table, varied: list[str]) -> str:
    """The worst cases first: failed ones, then by residual sway."""
    import pandas as pd

    failed = table[table["error"].astype(bool)]
    ok = table[~table["error"].astype(bool)].sort_values("residual_sway_rad", ascending=False)
    worst = pd.concat([failed, ok]).head(SUMMARY_ROWS)
    cols = [c for c in (*varied, "seed", *SUMMARY_METRICS) if c in worst]
    shown = worst[cols].copy()
    if "seed" in shown and shown["seed"].isna().all():
        shown = shown.drop(columns="seed")
    lines = [
        f"{len(table)} cases, {len(failed)} failed; worst {len(worst)} (failed first, then by "
        "residual sway):",
        shown.to_string(index=False, float_format=lambda v: f"{v:.4g}"),
    ]
    for _, row in failed.head(5).iterrows():
        lines.append(f"  case {row['case']} failed: {row['error']}")
    return "\n".join(lines)


def _ticks(values) -> list[str]:
    return [f"{v:.3g}" if isinstance(v, float) else str(v) for v in values]


def plots(table, varied: list[str], out: Path) -> list[Path]:
    """A heat map of the mean residual sway over each pair of varied settings, and for
    shapers over a rope error the measured residual against the theoretical curve."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    ok = table[~table["error"].astype(bool)]
    axes = [v for v in varied if ok[v].nunique() > 1]  # a setting held at one value is no axis
    for i, a in enumerate(axes):
        for b in axes[i + 1 :]:
            grid = ok.pivot_table(index=b, columns=a, values="residual_sway_rad", aggfunc="mean")
            if grid.empty:
                continue
            fig, ax = plt.subplots(figsize=(7, 5))
            image = ax.imshow(grid.to_numpy(), origin="lower", aspect="auto", cmap="viridis")
            ax.set_xticks(
                range(len(grid.columns)),
                [f"{v:.3g}" if isinstance(v, float) else v for v in grid.columns],
                rotation=45,
            )
            ax.set_yticks(
                range(len(grid.index)),
                [f"{v:.3g}" if isinstance(v, float) else v for v in grid.index],
            )
            ax.set_xlabel(a)
            ax.set_ylabel(b)
            fig.colorbar(image, ax=ax, label="residual sway [rad] (mean)")
            fig.tight_layout()
            path = out / f"heatmap_{a}_{b}.png"
            fig.savefig(path, dpi=90)
            plt.close(fig)
            written.append(path)
    if {"shaper.kind", "sim.rope_length_bias"} <= set(varied):
        written.append(_sensitivity_plot(ok, out))
    return written


def _sensitivity_plot(ok, out: Path) -> Path:
    """Residual of each shaper over the unshaped one's, at the frequency ratio the rope error
    gives (the shaper designs for the reported rope L (1 + bias), so the true frequency is
    sqrt(1 + bias) times its design frequency), beside crane_shaper.sensitivity's curve."""
    import matplotlib.pyplot as plt

    from crane_shaper.sensitivity import sensitivity_curve
    from crane_shaper.shapers import make_shaper

    fig, ax = plt.subplots(figsize=(8, 5))
    base = ok[ok["shaper.kind"] == "none"].groupby("sim.rope_length_bias")["residual_sway_rad"]
    unshaped = base.mean()
    for i, (kind, rows) in enumerate(ok[ok["shaper.kind"] != "none"].groupby("shaper.kind")):
        colour = f"C{i}"
        amplitudes, times = make_shaper(kind, 1.0, 0.0)
        r, v = sensitivity_curve(amplitudes, times, 1.0, ratios=[x / 100 for x in range(50, 151)])
        ax.plot(r, v, color=colour, label=f"{kind} theory")
        if not unshaped.empty:
            m = rows.groupby("sim.rope_length_bias")["residual_sway_rad"].mean()
            m = m[m.index.isin(unshaped.index)]
            ratio = [math.sqrt(1.0 + b) for b in m.index]
            ax.plot(ratio, m / unshaped[m.index], "o", color=colour, label=f"{kind} measured")
    ax.set_xlabel("true / design sway frequency [1]")
    ax.set_ylabel("residual vibration, over unshaped [1]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    path = out / "shaper_sensitivity.png"
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)
    return path


def report(out: Path) -> int:
    import json

    meta_path = out / "campaign.json"
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
    table = load_table(out)
    varied = [parse_vary(v, lhs=True).name for v in meta.get("vary", [])] or [
        c for c in table.columns if "." in c and c not in METRICS
    ]
    print(summary(table, varied))
    for path in plots(table, varied, out):
        print(f"crane-sweep: wrote {path}")
    print(f"crane-sweep: table {out / 'results.parquet'} ({len(table)} rows; also results.csv)")
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        if argv[:1] == ["report"]:
            if len(argv) != 2 or argv[1].startswith("-"):
                print("usage: crane-sweep report DIR", file=sys.stderr)
                return 2
            return report(Path(argv[1]))
        args = parse_args(argv)
        campaign = _campaign(args)
        lhs = bool(campaign["sample"])
        varies = [parse_vary(v, lhs=lhs) for v in campaign["vary"]]
        n = int(campaign["sample"].split(":")[1]) if lhs else None
        cases = plan_cases(varies, n, campaign["seed"], campaign["seeds"])
        base = load(paths.scenario_path(campaign["scenario"]))
        check_campaign(base, cases)
    except (SweepError, ScenarioError, FileNotFoundError) as exc:
        print(f"crane-sweep: {exc}", file=sys.stderr)
        return 2
    print(f"crane-sweep: {campaign['scenario']}: {len(cases)} cases into {args.out}", flush=True)
    try:
        status = run_campaign(
            base,
            cases,
            args.out,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            progress=not args.no_progress,
            description=campaign,
        )
    except SweepError as exc:
        print(f"crane-sweep: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        done = len(list((args.out / "cases").glob("*.json")))
        print(
            f"crane-sweep: interrupted; {done} of {len(cases)} cases on disk; --resume "
            "finishes the campaign",
            file=sys.stderr,
        )
        return 130
    print(
        f"crane-sweep: ran {status.ran} cases ({status.already_done} were done already), "
        f"{status.failed} failed"
    )
    return report(args.out)


if __name__ == "__main__":
    sys.exit(main())
