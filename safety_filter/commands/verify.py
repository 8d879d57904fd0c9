"""``safety-filter verify``: check stop distances against ISO 13855 / ISO/TS 15066.

Runs the analytic check and the closed-loop sweep (see :mod:`safety_filter.verify`), writes
``results.csv``, ``summary.json`` and ``report.md`` (with plots) into ``--out`` and exits 0 when
every case passes (PASS), 1 when any case violates (FAIL), 2 when no case violates but some could
not be evaluated (ERROR) and on a usage or input error (the configuration is checked before the
first case). ``--json`` prints the summary on stdout and nothing else; progress goes to stderr.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from ..config import PROFILES
from . import _args

#: Exit code of each verdict (usage and input errors exit 2 as well).
EXIT_CODES = {"PASS": 0, "FAIL": 1, "ERROR": 2}


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "verify",
        help="verify stop distances against ISO 13855 / ISO/TS 15066 (exit 1 on a violation)",
        description=(
            "Analytic check and closed-loop sweep of the filter's stop distances against ISO/TS "
            "15066 or ISO 13855. Writes results.csv, summary.json and report.md (with plots) to "
            "--out. Exit 0: every case passes; 1: a case violates; 2: a case could not be "
            "evaluated (and none violates), or a usage or input error. ISO terms (intrusion "
            "distance, uncertainties, detection) and the real robot go in a [verify] / "
            "[verify.plant] table of --config."
        ),
    )
    parser.add_argument(
        "--config", type=_args.input_file, help="filter settings TOML, optional [verify] table"
    )
    parser.add_argument("--robot", choices=sorted(PROFILES), help="robot profile (default: both)")
    parser.add_argument(
        "--standard",
        choices=("iso13855", "iso15066"),
        help="standard to check against (default iso15066, or the file's)",
    )
    parser.add_argument(
        "--cases", type=_args.count(0), help="closed-loop cases per robot (default 100, --quick 6)"
    )
    parser.add_argument(
        "--seed", type=_args.seed, default=0, help="seed of the closed-loop sweep (>= 0)"
    )
    parser.add_argument(
        "--workers",
        type=_args.count(1),
        default=None,
        help="local worker processes (default: the CPU count)",
    )
    parser.add_argument(
        "--out",
        type=_args.output_folder,
        default=Path("verify-results"),
        help="output folder (default ./verify-results)",
    )
    parser.add_argument("--resume", action="store_true", help="skip cases already in --out")
    parser.add_argument("--json", action="store_true", help="print summary.json on stdout")
    parser.add_argument("--quick", action="store_true", help="small sweep (smoke test, CI)")
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask distributed scheduler (extra 'distributed')",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..verify import Progress, SweepSettings, load_targets, run_campaign

    targets, iso = load_targets(args.config, args.robot, args.standard)
    _args.make_folder(args.out, "--out")
    sweep = SweepSettings.quick() if args.quick else SweepSettings()
    if args.cases is not None:
        sweep = SweepSettings(**{**sweep.__dict__, "closed_loop": args.cases})
    workers = args.workers or os.cpu_count() or 1
    options = {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()}
    extra = {
        "options": {k: v for k, v in options.items() if k not in ("func", "command")},
        "workers": 0 if args.scheduler else workers,
        "scheduler": args.scheduler,
        "closed_loop_cases_per_robot": sweep.closed_loop,
        "quick": args.quick,
    }
    result = run_campaign(
        targets,
        iso,
        args.out,
        sweep=sweep,
        seed=args.seed,
        workers=workers,
        scheduler=args.scheduler,
        resume=args.resume,
        progress=lambda total: Progress(total, stream=sys.stderr),
        extra_settings=extra,
    )
    summary = result.summary
    if args.json:
        print(json.dumps(summary, allow_nan=False))
    else:
        counts = summary["counts"]
        print(
            f"{summary['verdict']}: {counts['passed']} of {counts['cases']} cases pass, "
            f"{counts['violations']} violate, {counts['not_applicable']} not applicable, "
            f"{counts['errors']} errors ({iso.standard}); report {summary['files']['report']}"
        )
        for case in summary["worst_cases"][:3]:
            print(f"  worst margin {case['margin']:+.3f} m: {case['case_id']}")
        for text, count in list(summary["errors"].items())[:3]:
            print(f"  error in {count} cases: {' '.join(text.split())}")
    return EXIT_CODES[summary["verdict"]]
