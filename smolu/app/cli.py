"""The ``smolu`` command: studies from TOML files, over the library functions of :mod:`smolu.app.results`.

Exit codes: 0 success; 1 a study or run that cannot go on (one line on stderr naming the cause, no
traceback); 2 a usage error or a feature that is not available yet; 3 the results are written but a trust
check failed (:mod:`smolu.trust`; one line per failed check on stderr naming what to change; ``--accept-untrusted``
or ``--quick`` exit 0 and record the acceptance in summary.json); 130 interrupted (Ctrl-C; the run resumes from
its checkpoints when started again).
"""

from __future__ import annotations

import argparse
import logging
import pathlib
import sys

__all__ = ["main", "build_parser"]

log = logging.getLogger("smolu")

EPILOG = """\
examples:
  smolu compare examples/studies/flagship_abp_trap.toml      continuum + particles + comparison
  smolu run examples/studies/height3d_sedimentation.toml     continuum only
  smolu run study.toml --quick                               the study's [quick] sizes (a smoke test)
  smolu run study.toml --set numerics.grid.shape=[24,24,12]  override any key (TOML value syntax)
  smolu plot results/flagship_abp_trap                       redraw the figures of a results folder
  smolu check study.toml                                     validate only; smolu schema lists every key

A run killed at any point continues from its checkpoints when the same command is given again
(or with --resume); --fresh starts over. Results go to output.folder (default results/<name>).
"""


def _common(sub: bool) -> argparse.ArgumentParser:
    """-q/-v, accepted before and after the subcommand (the subcommand's copy must not reset them)."""
    p = argparse.ArgumentParser(add_help=False)
    g = p.add_argument_group("output and logging")
    kw = {"default": argparse.SUPPRESS} if sub else {}
    g.add_argument("-q", "--quiet", action="store_true", help="no progress bars, warnings and errors only", **kw)
    g.add_argument("-v", "--verbose", action="store_true", help="debug messages", **kw)
    return p


def _study_args(p: argparse.ArgumentParser, *, runs: bool = True) -> None:
    p.add_argument("study", type=pathlib.Path, help="study file (TOML)")
    p.add_argument("--quick", action="store_true", help="apply the study's [quick] overrides (small sizes)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a key of the study, e.g. --set ensemble.realizations=5000 (repeatable)")
    if runs:
        p.add_argument("--out", type=pathlib.Path, help="results folder (default: output.folder of the study, "
                                                        "else results/<name>)")
        g = p.add_mutually_exclusive_group()
        g.add_argument("--resume", action="store_true", help="require an earlier run of this study in the folder "
                                                             "and continue it (the default continues one if present)")
        g.add_argument("--fresh", action="store_true", help="discard earlier results of this study in the folder")
        p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
        p.add_argument("--accept-untrusted", action="store_true",
                       help="exit 0 even when a trust check fails (the failure stays in summary.json and summary.txt)")
        p.add_argument("--keep-checkpoints", action="store_true",
                       help="keep the checkpoint files after a successful run (default: removed)")


def _dask_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("distributed ensembles (Dask)")
    g.add_argument("--scheduler", metavar="ADDRESS", help="run the realizations on an existing Dask scheduler, "
                                                          "e.g. tcp://host:8786")
    g.add_argument("--workers", type=int, metavar="N", help="run on a local Dask cluster of N worker processes")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``smolu`` (subcommands run, ensemble, compare, closure-test, plot, check, schema)."""
    from .storage import package_version

    common = _common(True)
    parser = argparse.ArgumentParser(
        prog="smolu", parents=[_common(False)], formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG,
        description="Statistical mechanics of active colloids: Smoluchowski equations on grids, Brownian-dynamics "
                    "ensembles, and their comparison, driven by TOML study files.")
    parser.add_argument("--version", action="version", version=f"smolu {package_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    p = sub.add_parser("run", parents=[common], help="solve the continuum study (steady state or time evolution)",
                       description="Solve the Smoluchowski equation of the study: steady state (direct sparse solve) "
                                   "or time evolution with checkpoints; writes fields.h5, summary.txt and figures.")
    _study_args(p)
    p = sub.add_parser("ensemble", parents=[common], help="run the particle ensemble of the study",
                       description="Brownian dynamics of the study's [ensemble] (compiled ideal path or full "
                                   "hydrodynamics), resumable; writes ensemble.h5, summary.txt and figures.")
    _study_args(p)
    _dask_args(p)
    p = sub.add_parser("compare", parents=[common], help="continuum and ensemble, and their comparison per cell",
                       description="Run (or resume) the continuum and the ensemble of the study and compare them "
                                   "on the continuum's cells with the ensemble's standard errors.")
    _study_args(p)
    _dask_args(p)
    p = sub.add_parser("closure-test", parents=[common], help="test a pair closure against particles",
                       description="Test the study's [closure] against a particle ensemble (closures.testing).")
    _study_args(p)
    p = sub.add_parser("plot", parents=[common], help="redraw the figures of a results folder",
                       description="Redraw every figure from the files of a results folder.")
    p.add_argument("folder", type=pathlib.Path, help="results folder (or a study file: its output folder)")
    p.add_argument("--movie", action="store_true", help="also write movie.mp4 of a time evolution "
                                                        "(needs imageio-ffmpeg)")
    p = sub.add_parser("export", parents=[common], help="write a results folder in the ecosystem's formats",
                       description="Write the particles of ensemble.h5 as GSD (HOOMD-blue; OVITO) or extended XYZ, and "
                                   "the continuum frames of fields.h5 as VTK (.vtu per frame and a ParaView .pvd).")
    p.add_argument("folder", type=pathlib.Path, help="results folder")
    p.add_argument("--format", dest="formats", action="append", choices=("gsd", "xyz", "vtk"),
                   help="gsd, xyz or vtk (repeatable; default: every format the folder's files allow)")
    p = sub.add_parser("check", parents=[common], help="validate a study file without running it",
                       description="Validate a study file (keys, types, ranges, model rules, time-step bounds).")
    _study_args(p, runs=False)
    sub.add_parser("schema", parents=[common], help="list every key a study file may hold",
                   description="Every key of a study file with its type, default, allowed range and meaning.")
    return parser


def _setup_logging(args) -> None:
    level = logging.DEBUG if args.verbose else (logging.WARNING if args.quiet else logging.INFO)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(levelname)s: %(message)s" if args.verbose else "%(message)s"))
    root = logging.getLogger("smolu")
    root.handlers[:] = [handler]
    root.setLevel(level)
    root.propagate = False
    wlog = logging.getLogger("py.warnings")
    wlog.handlers[:] = [handler]
    wlog.propagate = False
    logging.captureWarnings(True)


def _load(args):
    from .study import StudyError, load_study, parse_value

    overrides = {}
    for item in args.overrides:
        if "=" not in item:
            raise StudyError(f"--set needs KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        overrides[key.strip()] = parse_value(value.strip())
    return load_study(args.study, overrides=overrides, quick=args.quick)


def _folder(args, study):
    from .results import ResultsFolder
    from .study import StudyError

    if args.out is not None:
        path = args.out
    elif study["output"]["folder"]:
        path = pathlib.Path(study["output"]["folder"])
    else:
        path = pathlib.Path("results") / study.name
    if args.quick and args.out is None:
        path = path.with_name(path.name + "_quick")
    if args.resume and not (path / "study.json").exists():
        raise StudyError(f"--resume: {path} holds no earlier run of this study")
    return ResultsFolder(path, study, fresh=args.fresh)


def _report(folder, args=None) -> int:
    """Print the summary; remove the checkpoints (unless ``--keep-checkpoints``); return the exit code of the trust
    verdict: 3 when a check failed, unless ``--accept-untrusted`` or ``--quick`` (a smoke test), which record the
    acceptance in the summary."""
    code = 0
    if args is not None:
        if not getattr(args, "keep_checkpoints", False):
            folder.remove_checkpoints()
        trust = folder.trust()
        failed = [c for c in trust.get("checks", []) if not c["ok"]]
        if failed:
            why = "--accept-untrusted" if args.accept_untrusted else "--quick" if args.quick else None
            if why:
                folder.accept_untrusted(why)
            else:
                code = 3
    text = (folder / "summary.txt").read_text() if (folder / "summary.txt").exists() else ""
    if text:
        print(text, end="")
    log.info("results in %s", folder.path)
    if code == 3:
        for c in failed:
            value = "nan" if c["value"] is None else f"{c['value']:.3g}"
            print(f"smolu: untrusted: {c['section']}: {c['name']} = {value} (limit {c['limit']:.3g}): {c['advice']}",
                  file=sys.stderr)
        print(f"smolu: {len(failed)} trust check(s) failed; the results are in {folder.path}; --accept-untrusted "
              "exits 0 with the flag kept in summary.json", file=sys.stderr)
    return code


def _draw(study, folder, *what, no_figures: bool = False) -> None:
    """The figures of ``what`` (continuum, ensemble, compare, hydrodynamics), drawn from the files the run has
    written (:mod:`smolu.app.plots`), unless ``--no-figures`` or ``output.figures = false``."""
    if no_figures or not study["output"]["figures"]:
        return
    from . import plots

    for w in what:
        if w == "continuum":
            plots.plot_continuum(folder.path, movie=study["output"]["movie"])
        elif w == "ensemble":
            plots.plot_ensemble(folder.path)
        elif w == "compare":
            plots.plot_compare(folder.path)
        else:
            plots.plot_hydrodynamics(folder.path)


def _cmd_run(args) -> int:
    from .results import run_continuum

    study = _load(args)
    folder = _folder(args, study)
    run_continuum(study, folder, quiet=args.quiet)
    _draw(study, folder, "continuum", no_figures=args.no_figures)
    return _report(folder, args)


def _cmd_ensemble(args) -> int:
    from .results import run_ensemble

    study = _load(args)
    _check_workers(args, study)
    folder = _folder(args, study)
    run_ensemble(study, folder, quiet=args.quiet, scheduler=args.scheduler, workers=args.workers)
    _draw(study, folder, "ensemble", no_figures=args.no_figures)
    return _report(folder, args)


def _cmd_compare(args) -> int:
    from .results import run_compare

    study = _load(args)
    _check_workers(args, study)
    folder = _folder(args, study)
    run_compare(study, folder, quiet=args.quiet, scheduler=args.scheduler, workers=args.workers)
    _draw(study, folder, "continuum", "ensemble", "compare", no_figures=args.no_figures)
    return _report(folder, args)


#: particle-steps below which a local Dask cluster does not pay: the ideal path runs 1.4e7 particle-steps/s on 2
#: cores (bench/bench_ideal.py), so 1e9 is about 70 s serial, against 10-20 s to start the workers and compile there
SMALL_WORK = 1e9


def _check_workers(args, study=None) -> None:
    from .study import StudyError

    if args.workers is not None and args.workers < 1:
        raise StudyError(f"--workers must be >= 1, got {args.workers}")
    ens = study["ensemble"] if study is not None else None
    if args.workers is not None and ens is not None and not ens["hydrodynamics"]:
        work = ens["realizations"] * ens["particles"] * ens["steps"]
        if work < SMALL_WORK:
            log.warning("warning: --workers %d: %.2g particle-steps (about %.0f s on one core of the ideal path) is too "
                        "little work to pay for starting %d Dask workers and compiling there (10-20 s); it will likely "
                        "run faster without --workers", args.workers, work, work / 1.4e7, args.workers)


def _cmd_closure_test(args) -> int:
    from .results import run_closure_test

    study = _load(args)
    folder = _folder(args, study)
    run_closure_test(study, folder, quiet=args.quiet)
    _draw(study, folder, "hydrodynamics")
    return _report(folder, args)


def _cmd_plot(args) -> int:
    from . import plots
    from .study import load_study

    folder = args.folder
    if folder.is_file():
        study = load_study(folder)
        folder = pathlib.Path(study["output"]["folder"] or pathlib.Path("results") / study.name)
    if not folder.is_dir():
        raise FileNotFoundError(f"results folder {folder} does not exist")
    for p in plots.plot_folder(folder, movie=args.movie):
        print(p)
    return 0


def _cmd_export(args) -> int:
    from .results import export_folder

    if not args.folder.is_dir():
        raise FileNotFoundError(f"results folder {args.folder} does not exist")
    for p in export_folder(args.folder, formats=args.formats):
        print(p)
    return 0


def _cmd_check(args) -> int:
    from .study import build_equation, build_grid, time_grid

    study = _load(args)
    grid = build_grid(study)
    eq = build_equation(study)
    if study["numerics"]["solver"] != "steady":
        tg = time_grid(study, eq, grid)
        log.info("time evolution: %d steps of dt = %.4g", tg["total"], tg["dt"])
    if study["ensemble"] is not None:
        from .study import ensemble_setup

        ensemble_setup(study)
    print(f"{args.study}: valid study {study.name!r} (model {study.model}, grid {'x'.join(map(str, grid.shape))})")
    return 0


def _cmd_schema(args) -> int:
    from .study import schema_text

    print(schema_text())
    return 0


COMMANDS = {"run": _cmd_run, "ensemble": _cmd_ensemble, "compare": _cmd_compare, "closure-test": _cmd_closure_test,
            "plot": _cmd_plot, "export": _cmd_export, "check": _cmd_check, "schema": _cmd_schema}


def main(argv=None) -> int:
    """Entry point of the ``smolu`` console script; returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, --version (0) and usage errors (2)
        return int(e.code or 0)
    _setup_logging(args)
    from particles.brownian.integrators import SimulationError

    from .schema import NotAvailableError, StudyError

    try:
        return COMMANDS[args.command](args)
    except NotAvailableError as e:
        print(f"smolu: {e}", file=sys.stderr)
        return 2
    except (StudyError, SimulationError, FileNotFoundError, ValueError, OSError) as e:
        if args.verbose:
            log.exception("details")
        msg = " ".join(str(e).split())
        print(f"smolu: error: {msg}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("smolu: interrupted; run the same command again to continue from the last checkpoint",
              file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
