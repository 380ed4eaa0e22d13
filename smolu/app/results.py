"""The results folder of a study, and the runs that fill it (resumable after any interruption).

One folder per study (``output.folder``, default ``results/<name>``)::

    study.toml            the study file as given;  study.json: the validated study (defaults, overrides)
    fields.h5             continuum fields, py-pde FileStorage (``pde.FileStorage(path).items()`` reads it)
    continuum.ckpt.h5     state of a time evolution every ``numerics.checkpoint_every`` steps
    moments.h5            the continuum's moments at every saved frame of a time evolution (also in summary.json)
    ensemble.h5           ensemble estimators (particles.brownian.estimators.save/load groups)
    ensemble.ckpt.h5      ensemble checkpoint (particles.brownian.ensemble, bit-exact resume)
    compare.h5            particle vs continuum per cell (groups ``xy``, ``xtheta`` or ``zu``)
    summary.txt           the numbers that matter (summary.json: the same, machine readable)
    *.png, movie.mp4      figures (:mod:`smolu.app.plots`, drawn by the CLI after the results are written)

Every HDF5 file carries the study (``study_toml``, ``study_json``) and ``smolu_version`` as attributes
(in fields.h5 as py-pde ``info``, JSON-encoded). Every file is written atomically (temporary file +
``os.replace``), so a run killed at any instant leaves each file either in its previous or its new
state. A run started again on the same folder continues from its checkpoints and ends in exactly the
state (same bits) of an uninterrupted run: the explicit steps are cut into the same chunks either way,
and the ensemble streams depend only on (seed, realization).
"""

from __future__ import annotations

import json
import logging
import math
import pathlib
import time

import numpy as np

from .progress import progress_bar
from .schema import NotAvailableError, StudyError
from .storage import atomic_path, package_version, read_fields
from .study import Study, build_equation, build_grid, build_initial, ensemble_setup, time_grid

__all__ = ["ResultsFolder", "package_version", "atomic_path", "run_continuum", "run_ensemble", "run_compare",
           "run_closure_test", "run_hydro_compare", "read_fields", "continuum_summary", "ensemble_summary",
           "export_folder"]

log = logging.getLogger("smolu")


class ResultsFolder:
    """Files of one study. ``fresh`` removes the previous results of this study; a folder that holds a
    different study is refused (StudyError) unless ``fresh``."""

    CHECKPOINTS = ("continuum.ckpt.h5", "ensemble.ckpt.h5", "ensemble.series.json")

    def __init__(self, path, study: Study, *, fresh: bool = False):
        self.path = pathlib.Path(path)
        self.study = study
        if self.path.exists() and not self.path.is_dir():
            raise StudyError(f"the results folder {self.path} is a file, not a folder: give --out (or output.folder) "
                             "a folder")
        self.path.mkdir(parents=True, exist_ok=True)
        old = self.path / "study.json"
        if old.exists():
            prev = json.loads(old.read_text())
            if fresh:
                self._remove_results()
            elif prev.get("physics") != study.physics_json():
                a, b = json.loads(prev.get("physics", "{}")), json.loads(study.physics_json())
                diff = sorted(_diff_keys(a, b))
                raise StudyError(f"results folder {self.path} holds a different study (differs in "
                                 f"{', '.join(diff[:6]) or 'its settings'}); use --fresh to replace it or "
                                 "--out for another folder")
        elif fresh:
            self._remove_results()
        self.write_text("study.toml", study.text)
        self.write_text("study.json", json.dumps({"physics": study.physics_json(), "study": study.data,
                                                  "overrides": study.overrides,
                                                  "smolu_version": package_version()}, indent=1, default=str))

    def _remove_results(self):
        for name in (*self.CHECKPOINTS, "fields.h5", "moments.h5", "ensemble.h5", "compare.h5", "summary.json",
                     "summary.txt"):
            (self.path / name).unlink(missing_ok=True)
        for p in self.path.glob("ensemble.ckpt.*.h5"):  # per-chunk checkpoints of distributed runs
            p.unlink()

    def remove_checkpoints(self) -> None:
        """Remove the checkpoint files (after a successful run: the finished results are in fields.h5 and
        ensemble.h5, from which a rerun re-analyses without recomputing)."""
        for name in self.CHECKPOINTS:
            (self.path / name).unlink(missing_ok=True)
        for p in self.path.glob("ensemble.ckpt.*.h5"):
            p.unlink()

    def __truediv__(self, name) -> pathlib.Path:
        return self.path / name

    @property
    def attrs(self) -> dict:
        """The attributes every HDF5 file of the folder carries."""
        return {"study_toml": self.study.text, "study_json": json.dumps(self.study.data, default=str),
                "smolu_version": package_version()}

    def write_text(self, name: str, text: str) -> None:
        with atomic_path(self.path / name) as tmp:
            tmp.write_text(text)

    def write_h5(self, name: str, groups: dict) -> pathlib.Path:
        """Write ``{group: (arrays, params)}`` with :func:`particles.brownian.estimators.save` into a new file
        (atomically), with :attr:`attrs` on the file."""
        import h5py

        from particles.brownian import estimators

        target = self.path / name
        with atomic_path(target) as tmp:
            for group, (arrays, params) in groups.items():
                estimators.save(tmp, group, params, **arrays)
            with h5py.File(tmp, "a") as f:
                for k, v in self.attrs.items():
                    f.attrs[k] = v
        return target

    def write_fields(self, times, fields, info: dict | None = None) -> pathlib.Path:
        """Continuum fields at ``times`` into fields.h5 through :class:`pde.FileStorage` (py-pde's tools read
        it back: ``pde.FileStorage(path)``), with the study and version in its ``info``."""
        import pde

        target = self.path / "fields.h5"
        with atomic_path(target) as tmp:
            storage = pde.FileStorage(tmp, info={**self.attrs, **(info or {})}, write_mode="truncate")
            storage.start_writing(fields[0])
            for t, f in zip(times, fields):
                storage.append(f, float(t))
            storage.end_writing()
            storage.close()
        return target

    # ------------------------------------------------------------------ summary
    def update_summary(self, section: str, lines: list[str], values: dict, checks=None) -> None:
        """Replace one section (``continuum``, ``ensemble``, ``compare``) of summary.json/summary.txt, with its trust
        ``checks`` (:class:`smolu.trust.Check`); ``summary.json["trust"]`` holds every section's checks and
        ``ok`` (all of them pass)."""
        p = self.path / "summary.json"
        data = json.loads(p.read_text()) if p.exists() else {}
        data[section] = {"lines": lines, "values": values,
                         "trust": [c.as_dict() for c in checks] if checks is not None else []}
        data.get("trust", {}).pop("accepted", None)  # a new result is judged afresh
        self._write_summary(data)

    def accept_untrusted(self, why: str) -> None:
        """Record in the summary that failed trust checks were accepted (``--accept-untrusted``, ``--quick``)."""
        p = self.path / "summary.json"
        if p.exists():
            data = json.loads(p.read_text())
            data.setdefault("trust", {})["accepted"] = why
            self._write_summary(data)

    def trust(self) -> dict:
        """``summary.json["trust"]``: ``{"ok", "checks": [...with "section"], "accepted"?}`` ({} without a summary)."""
        p = self.path / "summary.json"
        return json.loads(p.read_text()).get("trust", {}) if p.exists() else {}

    def _write_summary(self, data: dict) -> None:
        checks = [{"section": sec, **c} for sec in _SECTIONS if sec in data for c in data[sec].get("trust", [])]
        accepted = data.get("trust", {}).get("accepted")
        data["trust"] = {"ok": all(c["ok"] for c in checks), "checks": checks}
        if accepted:
            data["trust"]["accepted"] = accepted
        self.write_text("summary.json", json.dumps(data, indent=1, default=_json_default))
        head = [f"study {self.study.name} (model {self.study.model}), smolu {package_version()}",
                f"folder {self.path}"]
        if self.study.overrides:
            head.append("overrides: " + ", ".join(f"{k} = {json.dumps(v)}" for k, v in self.study.overrides.items()))
        body = []
        for sec in _SECTIONS:
            if sec in data:
                body += ["", f"[{sec}]", *data[sec]["lines"]]
        failed = [c for c in checks if not c["ok"]]
        body += ["", "[trust]", f"{len(checks) - len(failed)} of {len(checks)} checks pass" + (
            f"; FAILED (accepted: {accepted}):" if failed and accepted else "; FAILED:" if failed else "")]
        body += [f"  {c['section']}: {c['name']} = {_fmt(c['value'])} (limit {c['limit']:.3g}): {c['advice']}"
                 for c in failed]
        self.write_text("summary.txt", "\n".join(head + body) + "\n")


_SECTIONS = ("continuum", "ensemble", "compare", "hydrodynamics")


def _fmt(v) -> str:
    return "nan" if v is None else f"{v:.3g}"


def _json_default(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    return str(v)


def _diff_keys(a, b, prefix=""):
    out = set()
    for k in set(a) | set(b):
        va, vb = a.get(k), b.get(k)
        if isinstance(va, dict) and isinstance(vb, dict):
            out |= _diff_keys(va, vb, f"{prefix}{k}.")
        elif va != vb:
            out.add(f"{prefix}{k}")
    return out


# ---------------------------------------------------------------------------------------------- continuum
def _write_continuum_checkpoint(folder: ResultsFolder, data, step: int, frame_times, frames) -> None:
    import h5py

    with atomic_path(folder / "continuum.ckpt.h5") as tmp:
        with h5py.File(tmp, "w") as f:
            f["state"] = data
            f["frame_times"] = np.asarray(frame_times, float)
            f["frames"] = np.asarray(frames, float).reshape((-1,) + data.shape)
            f.attrs["step"] = int(step)
            f.attrs["physics"] = folder.study.physics_json()
            for k, v in folder.attrs.items():
                f.attrs[k] = v


def _read_continuum_checkpoint(folder: ResultsFolder):
    import h5py

    p = folder / "continuum.ckpt.h5"
    if not p.exists():
        return None
    with h5py.File(p, "r") as f:
        if f.attrs["physics"] != folder.study.physics_json():
            raise StudyError(f"{p} was written by a different study; use --fresh")
        return (f["state"][()], int(f.attrs["step"]), list(f["frame_times"][()]), list(f["frames"][()]))


def _evolve(study: Study, folder: ResultsFolder, eq, grid, *, quiet: bool):
    """Time evolution with checkpoints: ``(times, fields)`` of the saved frames (states of the model's own type)."""
    tg = time_grid(study, eq, grid)
    solver, dt, per, total, every = (study["numerics"]["solver"], tg["dt"], tg["steps_per_frame"], tg["total"],
                                     tg["checkpoint_every"])
    ck = _read_continuum_checkpoint(folder)
    proto = build_initial(study, grid)  # the model's state type (a ScalarField, or a FieldCollection: polar2d)

    def state(d):
        f = proto.copy()
        f.data[...] = d
        return f

    if ck is None:
        data, step, frame_times, frames = proto.data.copy(), 0, [0.0], [proto.data.copy()]
    else:
        data, step, frame_times, frames = ck
        log.info("resuming the %s evolution at step %d of %d from %s", solver, step, total,
                 folder / "continuum.ckpt.h5")
    log.info("%s evolution: t_end = %g in %d steps of dt = %.4g, %d frames, checkpoint every %d steps", solver,
             study["numerics"]["t_end"], total, dt, tg["frames"], every)
    # static fields: the compiled rate; time-dependent ones (a dragged or switched trap) step through the model's
    # evolve from the time of the step (the rate at each step's time, the stability bound re-checked)
    static_euler = solver == "euler" and not eq.time_dependent
    rhs = eq.make_evolution_rate(state(data), "numba") if static_euler else None
    bar = progress_bar(total, desc=f"{study.name}: {solver}", initial=step, quiet=quiet)
    with bar:
        while step < total:
            stop = min(total, (step // per + 1) * per, (step // every + 1) * every)
            n = stop - step
            if static_euler:
                for _ in range(n):
                    data = data + dt * rhs(data, 0.0)
            else:
                f = state(data)
                if solver == "euler":
                    try:
                        f = eq.evolve(f, t_range=n * dt, dt=dt, t_start=step * dt)
                    except ValueError as e:
                        if step == 0 or "non-negative" not in str(e):
                            raise
                        raise StudyError(f"the euler evolution produced negative densities by step {step} ({e}): the "
                                         "central scheme undershoots on a grid too coarse for it; refine "
                                         "numerics.grid.shape or use numerics.scheme = \"upwind\"") from None
                elif solver == "imex":
                    f = eq.evolve_imex(f, t_range=n * dt, dt=dt, t_start=step * dt)
                else:
                    f = eq.evolve_adaptive(f, t_range=n * dt, tolerance=study["numerics"]["tolerance"])
                data = f.data.copy()
            if not np.all(np.isfinite(data)):
                raise StudyError(f"the {solver} evolution produced non-finite densities by step {stop}; reduce "
                                 "numerics.dt or refine the grid")
            step = stop
            if step % per == 0:
                frame_times.append(step * dt)
                frames.append(data.copy())
            if step % every == 0 or step == total:
                _write_continuum_checkpoint(folder, data, step, frame_times, frames)
            bar.update(n)
    return frame_times, [state(d) for d in frames]


def _previous_values(folder: ResultsFolder, section: str) -> dict:
    p = folder / "summary.json"
    return json.loads(p.read_text()).get(section, {}).get("values", {}) if p.exists() else {}


def _finished_evolution(folder: ResultsFolder):
    """``(times, fields)`` of a finished time evolution of this study in the folder (fields.h5 written, no
    checkpoint left, or the checkpoint at the last step), else None. The folder holds only this study's results
    (:class:`ResultsFolder` refuses another study), so the file is this study's."""
    path = folder / "fields.h5"
    ck = folder / "continuum.ckpt.h5"
    if not path.exists() or ck.exists():
        return None
    times, fields, _ = read_fields(path)
    return list(times), fields


def run_continuum(study: Study, folder: ResultsFolder, *, quiet: bool = False) -> dict:
    """Solve the continuum study (steady state or time evolution), write fields.h5 and the summary section
    ``continuum``; returns the summary values (``field`` holds the final state, ``equation`` the model). The
    figures are drawn by the caller (:func:`smolu.app.plots.plot_continuum`)."""
    from . import trust as TR

    t0 = time.perf_counter()
    solver = study["numerics"]["solver"]
    finished = None
    with TR.record_warnings() as rec:
        grid = build_grid(study)
        eq = build_equation(study)
        if solver == "steady":
            log.info("steady state of %s on a %s grid", study.model, "x".join(map(str, grid.shape)))
            try:
                fields = [study.adapter.solve_steady(study, eq, grid)]
            except ValueError as e:
                raise StudyError(f"[numerics] of model {study.model!r}: {e}") from None
            times = [0.0]
        else:
            finished = _finished_evolution(folder)
            if finished is not None:
                times, fields = finished
                log.info("reusing the finished %s evolution in %s (--fresh recomputes it)", solver, folder / "fields.h5")
            else:
                times, fields = _evolve(study, folder, eq, grid, quiet=quiet)
    messages = rec.messages()
    if solver != "steady" and finished is not None:  # the warnings of the run that computed it
        messages = _previous_values(folder, "continuum").get("model_warnings", messages)
    for m in messages:
        log.warning("warning: %s", m)
    elapsed = time.perf_counter() - t0
    if study["output"]["fields"]:
        folder.write_fields(times, fields, info={"solver": solver, "model": study.model})
    values, lines = continuum_summary(study, eq, fields[-1])
    if solver != "steady":
        values["t_end"] = times[-1]
        lines.insert(0, f"{solver} evolution to t = {times[-1]:g} ({len(times)} frames)")
        values["series"] = _moment_series(study, eq, times, fields)
        folder.write_h5("moments.h5", {"series": ({k: np.asarray(v, float) for k, v in values["series"].items()},
                                                  {"columns": "one value per saved frame"})})
    t1 = time.perf_counter()
    coarse, coarse_field = TR.coarse_summary(study, with_field=True)
    order = 2 if study["numerics"]["scheme"] == "central" else 1
    err_field = TR.error_field(fields[-1], coarse_field, order)
    values["discretisation_error"] = TR.discretisation_errors(
        {k: values[k] for k in study.adapter.accuracy_keys + tuple(k for k, _ in study.adapter.compare_moments)
         if k in values}, coarse, order)
    checks = TR.continuum_checks(study, eq, fields[-1], values, coarse, messages)
    if "series" in values:
        checks += TR.series_checks(study, values["series"])
    if coarse is not None:
        lines.append("discretisation error (Richardson, grid coarser by 2): " + (", ".join(
            f"{k} {v:.2g}" for k, v in values["discretisation_error"].items()) or "none of the summary values")
            + f" ({time.perf_counter() - t1:.2f} s)")
    lines.append(f"solved in {elapsed:.2f} s")
    values["seconds"] = elapsed
    values["model_warnings"] = messages
    folder.update_summary("continuum", lines, values, checks)
    return {**values, "field": fields[-1], "equation": eq, "trust": checks, "error_field": err_field}


def _moment_series(study: Study, eq, times, fields) -> dict:
    """``{"time": [...], key: [...]}``: the continuum's summary values of every saved frame of a time evolution (the
    adapter's ``accuracy_keys`` and compared moments that it reports), in summary.json and moments.h5."""
    ad = study.adapter
    keys = [k for k in (*ad.accuracy_keys, *(k for k, _ in ad.compare_moments)) if not k.startswith("pressure")]
    rows = [continuum_summary(study, eq, f)[0] for f in fields]
    series = {"time": [float(t) for t in times]}
    for k in dict.fromkeys(keys):
        if all(np.isscalar(r.get(k)) for r in rows):
            series[k] = [float(r[k]) for r in rows]
    return series


def continuum_summary(study: Study, eq, field) -> tuple[dict, list[str]]:
    """The numbers that matter for this model (its adapter's ``summary``), against exact results where they
    exist (:mod:`particles.exact`): trap moments, sedimentation tails, the ideal-gas pressure sum rule."""
    ph = study["physics"]
    d_t, d_r, _ = study.adapter.diffusivities(study)
    # next to a plane boundary the mobilities depend on the height: the bulk values are named as such
    where = "" if getattr(study.geometry, "uniform", True) else f" (bulk values; kT mu(z) above the {ph['geometry']})"
    lines = [f"{study.model}: kT = {ph['kT']:g}, v0 = {ph['v0']:g}, D_T = {d_t:.4g}, D_R = {d_r:.4g}{where}, grid "
             f"{'x'.join(map(str, field.grid.shape))}, scheme {study['numerics']['scheme']}"]
    vals: dict = {}
    study.adapter.summary(study, eq, field, vals, lines)
    return vals, lines


# ---------------------------------------------------------------------------------------------- ensemble
def _ensemble_series_path(folder):
    return folder / "ensemble.series.json"


def _moment_row(positions, orientations, centre):
    from particles.brownian import estimators

    # only the moments a row keeps (x2, r4 and the nematic tensor were most of the cost: 0.11-0.14 s per sample of
    # the flagship's 2e5 realizations)
    mo = estimators.moments(positions, orientations, centres=centre, keys=("r2", "x4", "r_dot_p", "polar"))
    return {"r2": [float(mo["r2"][0]), float(mo["r2"][1])], "x4": [float(mo["x4"][0][0]), float(mo["x4"][1][0])],
            "r_dot_p": [float(mo["r_dot_p"][0]), float(mo["r_dot_p"][1])],
            "z": [float(positions[..., 2].mean()), float(positions[..., 2].mean(axis=1).std(ddof=1)
                                                         / math.sqrt(positions.shape[0]))],
            "p_z": [float(mo["polar"][0][2]), float(mo["polar"][1][2])]}


def run_ensemble(study: Study, folder: ResultsFolder, *, quiet: bool = False, scheduler: str | None = None,
                 workers: int | None = None) -> dict:
    """Run (or resume) the particle ensemble of the study; writes ensemble.h5 (final state, moments with
    standard errors, their time series, density on the continuum cells) and the summary section
    ``ensemble``. With ``scheduler``/``workers`` the realizations run on Dask
    (``particles.brownian.distributed.run_ensemble_distributed``, in one piece)."""
    from particles.brownian import estimators
    from particles.brownian.ensemble import read_checkpoint, run_hydro_ensemble, run_ideal_ensemble

    t0 = time.perf_counter()
    ens = study["ensemble"]
    kw = ensemble_setup(study)
    steps = ens["steps"]
    sample = ens["sample_every"] or max(1, steps // 10)
    every = ens["checkpoint_every"] or sample
    kind = "hydro" if ens["hydrodynamics"] else "ideal"
    ckpt = folder / "ensemble.ckpt.h5"
    centre = study.adapter.ensemble_centre(study)
    series_path = _ensemble_series_path(folder)
    series = json.loads(series_path.read_text()) if series_path.exists() else []
    done, ck_state = 0, None
    finished = None if ckpt.exists() else _finished_ensemble(folder, steps)
    if finished is not None:
        state, series = finished
        log.info("reusing the finished ensemble in %s (--fresh reruns it)", folder / "ensemble.h5")
        return _ensemble_results(study, folder, state, series, kind, 0.0, reused=True)
    if ckpt.exists():
        ck_state = read_checkpoint(ckpt)[0]
        done = ck_state.step
        log.info("resuming the ensemble at step %d of %d from %s", done, steps, ckpt)
    # rows after the checkpoint are recomputed (identically); a row of the checkpoint step itself may be
    # missing if the run was killed between the checkpoint and the series file
    series = [row for row in series if row["step"] <= done]
    if not series:
        series = [{"step": 0, "time": 0.0, **_moment_row(kw["positions"], kw["orientations"], centre)}]
    if ck_state is not None and series[-1]["step"] < done and (done % sample == 0 or done == steps):
        series.append({"step": done, "time": ck_state.time,
                       **_moment_row(ck_state.positions, ck_state.orientations, centre)})
    run = run_hydro_ensemble if kind == "hydro" else run_ideal_ensemble
    log.info("%s ensemble: %d realizations x %d particles, %d steps of dt = %g (samples every %d, checkpoint "
             "every %d steps)", kind, ens["realizations"], ens["particles"], steps, ens["dt"], sample, every)
    if scheduler is not None or workers is not None:
        try:
            from particles.brownian.distributed import run_ensemble_distributed
        except ImportError:
            raise NotAvailableError("distributed ensembles need particles.brownian.distributed (not installed or "
                                    "not written yet); run without --scheduler/--workers") from None
        dkw = {"n_workers": workers} if workers is not None else {}
        result = run_ensemble_distributed(kind, scheduler=scheduler, progress=not quiet, **dkw, **kw, n_steps=steps,
                                          checkpoint=ckpt, checkpoint_every=every, sample_every=sample)
        state = result.state
        series = series[:1] + [{"step": int(round(t / ens["dt"])), "time": float(t), **_moment_row(p, o, centre)}
                               for t, p, o in zip(result.times, result.positions, result.orientations)]
    else:
        bar = progress_bar(steps, desc=f"{study.name}: ensemble", initial=done, quiet=quiet)
        with bar:
            step = done
            state = None
            while step < steps or state is None:
                target = min(steps, (step // sample + 1) * sample, (step // every + 1) * every) if step < steps \
                    else steps
                result = run(**kw, n_steps=target, checkpoint=ckpt, checkpoint_every=every, resume=True)
                state = result.state
                bar.update(state.step - step)
                step = state.step
                if step % sample == 0 or step == steps:
                    if not series or series[-1]["step"] < step:
                        series.append({"step": step, "time": state.time,
                                       **_moment_row(state.positions, state.orientations, centre)})
                        folder.write_text(series_path.name, json.dumps(series))
    elapsed = time.perf_counter() - t0
    folder.write_text(series_path.name, json.dumps(series))
    return _ensemble_results(study, folder, state, series, kind, elapsed, resumed=bool(done))


def _finished_ensemble(folder: ResultsFolder, steps: int):
    """``(state, series)`` of a finished ensemble of this study in the folder (ensemble.h5 at the last step), or
    None."""
    from particles.brownian import estimators

    path = folder / "ensemble.h5"
    if not path.exists():
        return None
    arrays, params = estimators.load(path, "final")
    if int(params["step"]) != steps:
        return None
    ser, _ = estimators.load(path, "series")
    keys = [k for k in ser if k not in ("step", "time")]
    series = [{"step": int(ser["step"][i]), "time": float(ser["time"][i]),
               **{k: [float(x) for x in ser[k][i]] for k in keys}} for i in range(len(ser["step"]))]
    from particles.brownian.integrators import EnsembleState

    step = int(params["step"])  # the read-back state has no random streams: it is analysed, never stepped
    return EnsembleState(arrays["positions"], arrays["orientations"], None, step, float(params["time"]) / step), series


def _ensemble_results(study, folder, state, series, kind, elapsed, *, resumed=False, reused=False) -> dict:
    """ensemble.h5, the summary section ``ensemble`` with its trust checks, and the returned values."""
    from particles.brownian import estimators

    from . import trust as TR

    ens = study["ensemble"]
    steps = ens["steps"]
    centre = study.adapter.ensemble_centre(study)
    pos, ori = state.positions, state.orientations
    mo = estimators.moments(pos, ori, centres=centre)
    groups = {
        "final": ({"positions": pos, "orientations": ori}, {"step": state.step, "time": state.time, "kind": kind}),
        "moments": ({k: np.asarray(v[0]) for k, v in mo.items()} | {f"{k}_se": np.asarray(v[1]) for k, v in mo.items()},
                    {"centre": centre}),
        "series": ({"step": np.array([r["step"] for r in series]), "time": np.array([r["time"] for r in series]),
                    **{k: np.array([r[k] for r in series]) for k in ("r2", "x4", "r_dot_p", "z", "p_z")}},
                   {"columns": "mean, standard error"}),
    }
    grid = build_grid(study)
    names = study.adapter.density_names
    edges = estimators.edges_from_grid(grid)[:len(names)]
    c1, se = estimators.density(pos, ori, edges, names=names)
    groups["density"] = ({"c1": c1, "se": se, **{f"edges_{n}": e for n, e in zip(names, edges)}},
                         {"names": list(names)})
    folder.write_h5("ensemble.h5", groups)
    values, lines = ensemble_summary(study, mo, kind, state)
    if reused:
        values["seconds"] = _previous_values(folder, "ensemble").get("seconds")
        lines.append(f"{ens['realizations']} realizations x {ens['particles']} particles x {steps} steps (read "
                     "back from ensemble.h5)")
    else:
        lines.append(f"{ens['realizations']} realizations x {ens['particles']} particles x {steps} steps in "
                     f"{elapsed:.1f} s{' (resumed)' if resumed else ''}")
        values["seconds"] = elapsed
    checks = TR.ensemble_checks(study, values, series, kind)
    if study["numerics"]["solver"] != "steady":
        checks += TR.ensemble_series_checks(study, series, kind)
    folder.update_summary("ensemble", lines, values, checks)
    return {**values, "state": state, "series": series, "trust": checks}


def ensemble_summary(study: Study, mo: dict, kind: str, state) -> tuple[dict, list[str]]:
    """Moments with standard errors, against the exact trap moments where they apply (the adapter's
    ``exact_trap_moments``, ideal ensembles only)."""
    ad = study.adapter
    vals = {k: [np.asarray(v[0]).tolist(), np.asarray(v[1]).tolist()] for k, v in mo.items()}
    z = state.positions[..., 2].mean(axis=1)
    vals["mean_height"] = [float(z.mean()), float(z.std(ddof=1) / math.sqrt(len(z)))]
    vals["mean_polar"] = [float(mo["polar"][0][2]), float(mo["polar"][1][2])]
    lines = ad.ensemble_lines(kind, state, mo, vals)
    want = ad.exact_trap_moments(study) if kind == "ideal" else None
    if want is not None:
        zs = {k: (float(np.ravel(mo[k][0])[0]) - want[k]) / float(np.ravel(mo[k][1])[0]) for k in ("r2", "x4", "r_dot_p")}
        vals.update({f"exact_{k}": want[k] for k in zs}, **{f"z_{k}": v for k, v in zs.items()})
        lines.append(f"exact: <r^2> = {want['r2']:.5g} (z = {zs['r2']:+.2f}), <x^4> = {want['x4']:.5g} "
                     f"(z = {zs['x4']:+.2f}), <r.p> = {want['r_dot_p']:.5g} (z = {zs['r_dot_p']:+.2f}); "
                     "z = (particles - exact)/SE, includes the O(dt) bias and incomplete relaxation")
    return vals, lines


# ---------------------------------------------------------------------------------------------- compare
def run_compare(study: Study, folder: ResultsFolder, *, quiet: bool = False, scheduler=None, workers=None) -> dict:
    """Continuum and ensemble of the same study (each resumed or rerun), then the particle-vs-continuum
    comparison on the continuum's cells (the adapter's ``compare``): compare.h5 and the summary section
    ``compare``; with ``[closure] name = "mean_field"`` also :func:`run_hydro_compare`."""
    from . import trust as TR

    ad = study.adapter
    ad.check_compare(study)
    cont = run_continuum(study, folder, quiet=quiet)
    ens = run_ensemble(study, folder, quiet=quiet, scheduler=scheduler, workers=workers)
    field, state = cont["field"], ens["state"]
    min_counts = study["compare"]["min_counts"] if study["compare"] else 25.0
    groups, lines, vals = ad.compare(study, field, state, min_counts, error=cont.get("error_field"))
    lines.append("moments, continuum vs particles: " + ", ".join(
        f"<{label}> {cont[k]:.5g} vs {ens[k][0]:.5g} +- {ens[k][1]:.2g}" for k, label in ad.compare_moments))
    initial = None
    checks = []
    if study["numerics"]["solver"] != "steady":  # both sides must start from the same density, end at one time
        c0 = {k: v[0] for k, v in cont["series"].items() if k != "time"}  # frame 0 is the initial density
        initial = (c0, ens["series"][0])
        checks += TR.time_checks(study, cont, ens)
        lines += TR.time_lines(study, cont, ens)
    checks = TR.compare_checks(study, vals, cont, ens, cont.get("discretisation_error", {}), initial) + checks
    folder.write_h5("compare.h5", groups or {"moments": ({}, {})})
    folder.update_summary("compare", lines, vals, checks)
    if study["closure"]["name"] == "mean_field":
        vals["hydrodynamics"] = run_hydro_compare(study, folder, field.grid, quiet=quiet)
    return vals


def run_closure_test(study: Study, folder: ResultsFolder, *, quiet: bool = False) -> dict:
    """``smolu closure-test``: the hydrodynamic ensemble of the study's ``[closure]`` table and the closures'
    predictions: the model's own test where its adapter has one (``run_closure_test``: the confined dipoles), else
    N particles per trap with RPY and the closures' two-body velocity and density (:func:`run_hydro_compare`), on
    the study's grid."""
    own = getattr(study.adapter, "run_closure_test", None)
    if own is not None:
        return own(study, folder, build_grid(study), quiet=quiet)
    return run_hydro_compare(study, folder, build_grid(study), quiet=quiet)


def run_hydro_compare(study: Study, folder: ResultsFolder, grid, *, quiet: bool = False) -> dict:
    """The ``[closure] name = "mean_field"`` part of ``compare`` (a trap; the adapter's ``hydro_compare_kwargs``):
    N particles per trap with RPY hydrodynamics against the continuum without and with the mean-field closure
    (:mod:`smolu.compare.hydro`); hydro.h5, summary section ``hydrodynamics``."""
    from ..compare.hydro import compare_trap_hydrodynamics

    kw = study.adapter.hydro_compare_kwargs(study)
    cl = study["closure"]
    total = cl["steps"] + cl["samples"] * cl["sample_every"]
    with progress_bar(total, desc=f"{study.name}: hydrodynamic ensemble", quiet=quiet) as bar:
        res = compare_trap_hydrodynamics(
            study.geometry, **kw, n_particles=cl["n_particles"], grid=grid, realizations=cl["realizations"],
            steps=cl["steps"], dt=cl["dt"], seed=cl["seed"], sample_every=cl["sample_every"], samples=cl["samples"],
            progress=lambda done, tot: bar.update(done - bar.n))
    arrays = {k: np.asarray(getattr(res, k)) for k in ("r_edges", "continuum_ideal", "continuum_mean_field",
                                                       "continuum_tabulated", "continuum_excluded_volume",
                                                       "continuum_tabulated_oriented",
                                                       "particles", "particles_se", "g_r", "g")}
    values = {k: getattr(res, k) for k in ("r2_exact_ideal", "r2_continuum_ideal", "r2_continuum_mean_field",
                                           "r2_continuum_tabulated", "r2_continuum_excluded_volume",
                                           "r2_continuum_tabulated_oriented",
                                           "r2_particles", "r2_particles_se", "n_particles", "realizations",
                                           "picard_iterations")}
    if res.closure_report is not None:
        values["closure_test"] = {"chi2_per_dof": res.closure_report.chi2_per_dof,
                                  "relative_error": res.closure_report.relative_error,
                                  "cells": res.closure_report.cells}
    if res.closure_report_theta is not None:
        values["closure_test_theta"] = {"chi2_per_dof": res.closure_report_theta.chi2_per_dof,
                                        "relative_error": res.closure_report_theta.relative_error,
                                        "cells": res.closure_report_theta.cells, "theta_bins": 4}
    folder.write_h5("hydro.h5", {"radial": (arrays, values)})
    folder.update_summary("hydrodynamics", res.summary_lines(), values)
    return values


# ---------------------------------------------------------------------------------------------- export
def export_folder(path, formats=None) -> list:
    """Write the results of a folder in the ecosystem's formats (``smolu export``): the final particles of
    ensemble.h5 as ``ensemble.gsd`` (:func:`particles.brownian.export.write_gsd`) and ``ensemble.xyz`` (one frame
    per realization for N > 1 interacting particles, one frame of all M realizations for N = 1), and the frames of
    fields.h5 as ``vtk/fields_<i>.vtu`` with ``vtk/fields.pvd`` (:func:`smolu.export.write_vtk_series`). ``formats``:
    a subset of ``("gsd", "xyz", "vtk")`` (default: every one the folder's files allow). Returns the paths."""
    from particles.brownian import estimators
    from particles.brownian import export as X

    from .storage import read_study

    folder = pathlib.Path(path)
    study = read_study(folder)
    out = []
    want = set(formats or ("gsd", "xyz", "vtk"))
    ens = folder / "ensemble.h5"
    if want & {"gsd", "xyz"}:
        if not ens.exists():
            if formats:
                raise FileNotFoundError(f"{folder} holds no ensemble.h5 to export as {'/'.join(sorted(want - {'vtk'}))}")
        else:
            arrays, params = estimators.load(ens, "final")
            pos, ori = arrays["positions"], arrays["orientations"]
            if pos.shape[1] == 1:
                pos, ori = pos.reshape(1, -1, 3), ori.reshape(1, -1, 3)
            planar = bool(np.all(pos[..., 2] == pos[0, 0, 2])) and bool(np.all(ori[..., 2] == 0))
            times = [params["time"]] * pos.shape[0]
            if "gsd" in want:
                out.append(X.write_gsd(folder / "ensemble.gsd", pos, ori, times=times, dimensions=2 if planar else 3))
            if "xyz" in want:
                out.append(X.write_xyz(folder / "ensemble.xyz", pos, ori, times=times))
    if "vtk" in want:
        fpath = folder / "fields.h5"
        if not fpath.exists():
            if formats:
                raise FileNotFoundError(f"{folder} holds no fields.h5 to export as vtk")
        else:
            from ..export import write_vtk_series

            times, fields, _ = read_fields(fpath)
            out.append(write_vtk_series(folder / "vtk", build_equation(study), times, fields))
    if not out:
        raise FileNotFoundError(f"{folder} holds neither ensemble.h5 nor fields.h5")
    return out
