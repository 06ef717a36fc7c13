# The `hhv-campaign` command line: run, list, report, overhead. Wiring only; a bad campaign file
# or option gets one line on stderr ("hhv-campaign: error: …") and exit status 2.
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from hhv_campaign import __version__
from hhv_campaign import spec as specmod
from hhv_campaign.spec import CampaignError

EXIT_BAD_INPUT = 2
EXIT_FAILED_RUNS = 1
EXIT_INTERRUPTED = 130


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        self.exit(EXIT_BAD_INPUT, f"hhv-campaign: error: {message} (see 'hhv-campaign --help')\n")


def _campaign_args(p):
    p.add_argument("campaign", type=Path, help="campaign file (TOML)")
    p.add_argument("--hhv", default=None, help="the hhv binary (default: [campaign] hhv, "
                   "$HHV_BIN/hhv, build/bin/hhv)")
    p.add_argument("--shared-dir", type=Path, default=None,
                   help="what ${shared} means in cycle paths (default: $HHV_SHARED_DIR or ../shared)")


def _parser():
    ap = _Parser(prog="hhv-campaign", description="Matrices of `hhv run --json` runs on Dask "
                 "distributed, into one Parquet table (docs/campaigns.md).")
    ap.add_argument("--version", action="version", version=f"hhv-campaign {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("run", help="run the campaign's runs that the table lacks")
    _campaign_args(r)
    r.add_argument("-o", "--output", type=Path, default=None,
                   help="Parquet table (default: <campaign name>.parquet in the current folder)")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="an existing Dask scheduler (default: an embedded LocalCluster)")
    g.add_argument("--serial", action="store_true", help="no Dask: one run after the other here")
    r.add_argument("--workers", type=int, default=None,
                   help="LocalCluster worker processes (default: this machine's cores)")
    r.add_argument("--retry-failed", action="store_true", help="run again the runs that failed")
    r.add_argument("--limit", type=int, default=None, help="at most this many new runs")
    r.add_argument("--batch", type=int, default=20,
                   help="write the table every this many runs (and every 10 s)")
    pg = r.add_mutually_exclusive_group()
    pg.add_argument("--no-progress", action="store_true", help="never show the progress bar")
    pg.add_argument("--progress", action="store_true", help="show it even off a terminal")
    ls = sub.add_parser("list", help="the runs of a campaign and which the table has")
    _campaign_args(ls)
    ls.add_argument("-o", "--output", type=Path, default=None)
    rp = sub.add_parser("report", help="summary table and PNG plots of a results table")
    rp.add_argument("table", type=Path)
    rp.add_argument("-o", "--output", type=Path, default=None, metavar="DIR",
                    help="folder for summary.md and the PNGs (default: no files, summary only)")
    ov = sub.add_parser("overhead", help="per-run overhead of Dask: the same runs serially and "
                        "on a one-worker LocalCluster, timed")
    _campaign_args(ov)
    ov.add_argument("--runs", type=int, default=20, help="how many of the campaign's runs (first N)")
    ov.add_argument("--workers", type=int, default=1, help="LocalCluster workers (default 1)")
    return ap


def _load(args):
    shared = args.shared_dir or specmod.default_shared_dir()
    head = {}
    if args.campaign.exists():
        try:
            head = specmod.read_toml(args.campaign).get("campaign", {})
        except CampaignError as e:
            raise CampaignError(f"{args.campaign}: {e}") from None
    hhv = specmod.resolve_hhv(args.hhv, head.get("hhv") if isinstance(head, dict) else None)
    return specmod.load(args.campaign, hhv, shared), hhv, shared


def _out(args, campaign) -> Path:
    return args.output if args.output is not None else Path(f"{campaign.name}.parquet")


def _cmd_run(args) -> int:
    if args.workers is not None and args.workers < 1:
        raise CampaignError("--workers must be at least 1")
    if args.batch < 1:
        raise CampaignError("--batch must be at least 1")
    campaign, hhv, shared = _load(args)
    out = _out(args, campaign)
    if not out.parent.is_dir():
        raise CampaignError(f"{out.parent}: no such folder for the table")
    progress = False if args.no_progress else True if args.progress else None
    from hhv_campaign.execute import execute  # pyarrow, distributed: only once the file is good
    res = execute(campaign, out, hhv, shared, scheduler=args.scheduler, workers=args.workers,
                  serial=args.serial, retry_failed=args.retry_failed, progress=progress,
                  batch=args.batch, limit=args.limit)
    where = "serial" if args.serial else args.scheduler or f"LocalCluster ({args.workers or 'all cores'})"
    msg = (f"hhv-campaign: {campaign.name}: {res.total} runs, {res.skipped} already in the table, "
           f"{res.done} run now ({res.ok} ok, {res.failed} failed) on {where} in {res.wall_s:.1f} s; "
           f"table {out}")
    print(msg, file=sys.stderr)
    if res.interrupted:
        print(f"hhv-campaign: interrupted: the table has every finished run; run the same command "
              f"again to resume ({res.total - res.skipped - res.done} to go)", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_FAILED_RUNS if res.failed else 0


def _cmd_list(args) -> int:
    from hhv_campaign import table as tbl
    campaign, hhv, shared = _load(args)
    have = {r["run_id"]: r.get("status") for r in tbl.read_rows(_out(args, campaign))}
    d = campaign.path.resolve().parent
    for r in campaign.runs:
        argv, cal = specmod.argv_of(r, hhv, d, shared)
        cal_txt = " ".join(f"{k}={v}" for k, v in sorted(cal.items()))
        print(f"{r.index:5d} {r.run_id} {have.get(r.run_id, 'todo'):7s} {r.options['scenario']} "
              f"{' '.join(argv[2:])}{'  [' + cal_txt + ']' if cal_txt else ''}")
    return 0


def _cmd_report(args) -> int:
    from hhv_campaign.report import report
    if not args.table.is_file():
        raise CampaignError(f"{args.table}: no such table")
    print(report(args.table, args.output), end="")
    return 0


def _cmd_overhead(args) -> int:
    from hhv_campaign import table as tbl
    from hhv_campaign.execute import execute
    campaign, hhv, shared = _load(args)
    n = min(args.runs, len(campaign.runs))
    campaign.runs = campaign.runs[:n]
    with tempfile.TemporaryDirectory(prefix="hhv-campaign-overhead-") as tmp:
        serial = execute(campaign, Path(tmp) / "serial.parquet", hhv, shared, serial=True,
                         progress=False, batch=n)
        dask = execute(campaign, Path(tmp) / "dask.parquet", hhv, shared, workers=args.workers,
                       progress=False, batch=n)
        if serial.interrupted or dask.interrupted:
            return EXIT_INTERRUPTED
        # Each run's own wall time (exec.wall_s, the hhv subprocess) taken out of both, so that
        # what is left is the cost around the runs, whatever the machine's load does to them.
        in_runs = {name: sum(r.get("exec.wall_s") or 0.0
                             for r in tbl.read_rows(Path(tmp) / f"{name}.parquet"))
                   for name in ("serial", "dask")}
    runs_s = dask.wall_s - dask.startup_s - dask.shutdown_s
    per_run_ms = (runs_s * args.workers - serial.wall_s) / n * 1e3
    around_serial_ms = (serial.wall_s - in_runs["serial"]) / n * 1e3
    around_dask_ms = (runs_s * args.workers - in_runs["dask"]) / n * 1e3
    print(f"{n} runs of {campaign.name}: serial {serial.wall_s:.2f} s "
          f"({serial.wall_s / n * 1e3:.0f} ms/run); Dask LocalCluster with {args.workers} "
          f"worker(s): {dask.wall_s:.2f} s = cluster start {dask.startup_s:.2f} s + runs "
          f"{runs_s:.2f} s + stop {dask.shutdown_s:.2f} s; overhead per run "
          f"{per_run_ms:+.1f} ms (worker-seconds beyond serial / runs)")
    print(f"outside the runs' own wall time: serial {around_serial_ms:.1f} ms/run, Dask "
          f"{around_dask_ms:.1f} ms/run; Dask's cost per run {around_dask_ms - around_serial_ms:+.1f}"
          f" ms (independent of how long the runs take)")
    return 0


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        return {"run": _cmd_run, "list": _cmd_list, "report": _cmd_report,
                "overhead": _cmd_overhead}[args.command](args)
    except CampaignError as e:
        print(f"hhv-campaign: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        return 0
