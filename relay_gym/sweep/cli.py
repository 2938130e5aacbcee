"""``relay-sweep``: run a grid of relay-train runs and their evaluations, and report on it.

    relay-sweep GRID.yaml [--backend local|ray] [--address ADDR] [--max-concurrent N]
                [--cpus-per-run C] [--out OUT] [--only KEY=VALUE ...] [--dry-run] [--force]
                [--no-progress]
    relay-sweep report OUT [--report-dir DIR] [--bootstrap B] [--bootstrap-seed S] [--plots]

The grid file's keys: :mod:`relay_gym.sweep.grid`; the results tree: :mod:`relay_gym.sweep.cells`;
what a cell does (skip, resume, retry once): :mod:`relay_gym.sweep.execute`; the report:
:mod:`relay_gym.sweep.report`. Before anything runs (also with ``--dry-run``) the grid file, the
options and every cell's relay-train settings are checked (one line, exit status 2), and a grid
of more than :data:`~relay_gym.sweep.grid.MAX_CELLS` cells is refused unless ``--force``.
``--only`` restricts the cells run this time (:mod:`relay_gym.sweep.selection`).
Exit status: 0 when every cell is finished, 1 when some failed (their errors are in their
``.cell.json`` records) or the sweep could not write its records (a full disk: one line), 2 for
a bad command line or grid, 128 + the signal after Ctrl-C / SIGTERM / SIGHUP. ``report``: 0 for
a complete report, 1 for a partial one (its first line says why), 2 when there is none.

Both parsers are of :class:`~relay_gym.evaluation.options.CommandParser`: an option that takes one
value and is given twice (``--out a --out b``) is refused with one line (exit status 2), never
cut to its last use; a flag may be repeated.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import TYPE_CHECKING

from relay_gym.evaluation.options import CommandParser
from relay_gym.sweep.grid import MAX_CELLS, GridError, check_size, load_grid

if TYPE_CHECKING:
    from relay_gym.sweep.cells import Cell
    from relay_gym.sweep.run import SweepSummary


def build_parser() -> argparse.ArgumentParser:
    """The parser of a sweep run (``report`` has its own: :func:`build_report_parser`)."""
    p = CommandParser(
        prog="relay-sweep",
        description="Train and evaluate every (algorithm, scenario, K, seed) cell of a grid "
        "file: relay-train into OUT/<algorithm>/<scenario>/<K>/<seed>, then relay-eval of that "
        "run folder and the baseline on the grid's fixed states. Finished cells are skipped, "
        "interrupted ones resumed from their checkpoints, a failed cell is tried once more and "
        "its error kept; one cell never stops the grid. 'relay-sweep report OUT' makes the "
        "tables and figures.",
    )
    p.add_argument("grid", metavar="GRID.yaml", help="the grid file")
    p.add_argument("--backend", choices=["local", "ray"], default="local",
                   help="local: subprocesses on this machine (default); ray: one Ray task per "
                   "cell (needs the relay-gym[ray] extra)")  # fmt: skip
    p.add_argument("--address", metavar="ADDR",
                   help="with --backend ray: the cluster's head (host:port, or 'auto'); default: "
                   "a local Ray instance, stopped at the end")  # fmt: skip
    p.add_argument("--max-concurrent", type=int, metavar="N",
                   help="cells at once (default: local: CPUs / --cpus-per-run; ray: as many as "
                   "the cluster's CPUs allow)")  # fmt: skip
    p.add_argument("--cpus-per-run", type=int, default=1, metavar="C",
                   help="CPUs per cell: its threads (OMP_NUM_THREADS), relay-eval's workers, "
                   "the Ray task's num_cpus (default: 1)")  # fmt: skip
    p.add_argument("--out", metavar="OUT", help="results tree (default: the grid's 'out')")
    p.add_argument("--only", action="append", default=[], metavar="KEY=VALUE",
                   help="run only the cells with these values (keys: name, scenario, K, seed; "
                   "values: a comma list); repeatable: uses of one key add, different keys "
                   "must all match; the other cells are left as they are")  # fmt: skip
    p.add_argument(
        "--dry-run",
        action="store_true",
        help="print each cell's state and the commands it would run; run nothing",
    )
    p.add_argument("--force", action="store_true",
                   help=f"run a grid of more than {MAX_CELLS:,} cells (refused without "
                   "it)")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def build_report_parser() -> argparse.ArgumentParser:
    """The parser of ``relay-sweep report``."""
    from relay_gym.evaluation.stats import BOOTSTRAP_SEED, N_RESAMPLES

    p = CommandParser(
        prog="relay-sweep report",
        description="Per (algorithm, scenario, K) of a sweep's results tree: success and V with "
        "stratified bootstrap intervals over seeds and states, IQM over seeds, V / baseline V, "
        "probability of improvement over the baseline; a Markdown and a CSV table, the figure "
        "V / baseline V against K, and learning curves over seeds.",
    )
    p.add_argument("out", metavar="OUT", help="the sweep's results tree")
    p.add_argument("--report-dir", metavar="DIR", help="where to write (default: OUT/report)")
    p.add_argument("--bootstrap", type=int, default=N_RESAMPLES, metavar="B",
                   help=f"bootstrap resamples (default: {N_RESAMPLES})")  # fmt: skip
    p.add_argument("--bootstrap-seed", type=int, default=BOOTSTRAP_SEED,
                   help=f"seed of the bootstrap (default: {BOOTSTRAP_SEED})")  # fmt: skip
    p.add_argument("--no-figures", action="store_true", help="tables only")
    p.add_argument("--plots", action="store_true",
                   help="also rliable's performance profile and aggregate intervals of the "
                   "finished cells (needs the extra 'rliable')")  # fmt: skip
    p.add_argument("--grid", metavar="GRID.yaml",
                   help="the grid file (default: the grid the sweep recorded in "
                   "OUT/sweep.json)")  # fmt: skip
    return p


def report_main(argv: list[str]) -> int:
    """``relay-sweep report``; returns the exit status."""
    from relay_gym.sweep.report import write_report
    from relay_gym.sweep.report_interop import RLIABLE_MISSING, rliable_installed

    parser = build_report_parser()
    args = parser.parse_args(argv)
    if args.bootstrap < 1:
        parser.error(f"--bootstrap: got {args.bootstrap}; must be >= 1")
    plots = args.plots and rliable_installed()
    if args.plots and not plots:
        print(f"relay-sweep report: {RLIABLE_MISSING}", file=sys.stderr)
    try:
        written, complete = write_report(args.out, args.report_dir, n_resamples=args.bootstrap,
                                         seed=args.bootstrap_seed, figures=not args.no_figures,
                                         grid=args.grid, plots=plots)  # fmt: skip
    except (ValueError, OSError) as exc:
        parser.exit(2, f"relay-sweep report: error: {exc}\n")
    for path in written:
        print(f"relay-sweep report: wrote {path}")
    if not complete:
        first = written[1].read_text().splitlines()[0].replace("**", "")
        print(f"relay-sweep report: {first}", file=sys.stderr)
        return 1
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``relay-sweep`` console script; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "report":
        return report_main(argv[1:])
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.address is not None and args.backend != "ray":
        parser.error("--address names a Ray cluster: give it with --backend ray")
    if args.max_concurrent is not None and args.max_concurrent < 1:
        parser.error(f"--max-concurrent: got {args.max_concurrent}; must be >= 1")
    if args.cpus_per_run < 1:
        parser.error(f"--cpus-per-run: got {args.cpus_per_run}; must be >= 1")
    from relay_gym.sweep.selection import parse_only
    from relay_gym.sweep.settings_check import resolve_grid_settings

    try:
        grid = load_grid(args.grid)
        only = parse_only(args.only, grid)
        warning = check_size(grid, args.force)
        settings = resolve_grid_settings(grid)
    except GridError as exc:
        parser.exit(2, f"relay-sweep: error: {exc}\n")
    if warning:
        print(f"relay-sweep: warning: {warning}", file=sys.stderr)
    if args.backend == "ray" and not args.dry_run:
        from relay_gym.evaluation.ray_backend import INSTALL_HINT, ray_installed

        if not ray_installed():
            parser.exit(2, f"relay-sweep: error: --backend ray: {INSTALL_HINT}\n")
    from pathlib import Path

    from relay_gym.sweep.cells import iter_cells
    from relay_gym.sweep.run import SweepInterrupted, plan_lines, run_sweep

    if args.dry_run:
        for line in plan_lines(iter_cells(grid, args.out), settings, only):
            print(line)
        root = Path(args.out if args.out is not None else grid.out).resolve()
        selected = 0 if only is None else sum(map(only, iter_cells(grid, args.out)))
        chosen = "" if only is None else f", {selected} selected by {only.describe()}"
        print(f"relay-sweep: {grid.n_cells} cells in {root}{chosen} (dry run: nothing started)")
        return 0
    for line in drift_warnings(iter_cells(grid, args.out), settings, only):
        print(line, file=sys.stderr)
    try:
        summary = run_sweep(grid, backend=args.backend, address=args.address,
                            max_concurrent=args.max_concurrent, cpus_per_run=args.cpus_per_run,
                            progress_bar=not args.no_progress, out=args.out,
                            check_settings=False, only=only)  # fmt: skip
    except ValueError as exc:
        parser.exit(2, f"relay-sweep: error: {exc}\n")
    except SweepInterrupted as exc:
        print("relay-sweep: interrupted; finished cells are kept and running ones were stopped "
              "(relay-train wrote a checkpoint). Run the same command again to continue.",
              file=sys.stderr)  # fmt: skip
        return 128 + int(exc.signum)
    failed = [r for r in summary.results if r["state"] == "failed"]
    for r in failed:
        name = "/".join(str(k) for k in r["key"])
        last = r["errors"][-1] if r["errors"] else {}
        tail = (last.get("tail") or "").strip().splitlines()
        print(f"relay-sweep: cell {name} failed ({last.get('phase')}, exit status "
              f"{last.get('rc')}): {tail[-1] if tail else ''}", file=sys.stderr)  # fmt: skip
    timing = ""
    if summary.results:
        timing = (f"; {summary.wall_s:.1f} s, scheduler overhead "
                  f"{summary.overhead_per_cell_s:.2f} s per cell run")  # fmt: skip
    if summary.fatal:  # one line: the sweep could not keep its records
        print(f"relay-sweep: error: {summary.fatal}; the sweep stopped with nothing "
              "half-written. Free space on the tree and run the same command again",
              file=sys.stderr)  # fmt: skip
        return 1
    print(summary_line(summary) + timing)
    return 1 if failed else 0


def drift_warnings(cells: Iterable[Cell], settings: Mapping[tuple, object],
                   only: Callable[[Cell], bool] | None) -> Iterator[str]:  # fmt: skip
    """A warning line for every selected cell whose run folder was trained with other settings
    than the grid resolves now (:func:`~relay_gym.sweep.settings_check.settings_drift`); the
    sweep keeps such a cell as it is (resumed with its own settings, or skipped when finished)."""
    from relay_gym.sweep.settings_check import drift_note, settings_drift

    for cell in cells:
        if only is not None and not only(cell):
            continue
        drift = settings_drift(cell, settings)
        if drift:
            yield f"relay-sweep: warning: cell {cell.rel}: {drift_note(drift)}"


def summary_line(summary: SweepSummary) -> str:
    """The sweep's counts in one line (:meth:`SweepSummary.counts`)."""
    c = summary.counts()
    left = f", {c['not_selected']} not selected (--only)" if c["not_selected"] else ""
    return (f"relay-sweep: {c['cells']} cells: {c['already_finished']} already finished, "
            f"{c['finished_now']} finished now ({c['trained']} trained, {c['retried']} retried), "
            f"{c['failed']} failed, {c['interrupted']} interrupted{left}")  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())
