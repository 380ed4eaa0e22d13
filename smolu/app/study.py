"""Study files: a TOML description of one study (physics, numerics, ensemble, output), validated before
anything runs, and the library objects built from it.

A study file has the tables ``[study]`` (``model``: one of the registered models, :data:`MODELS`),
``[physics]`` (radius b [length], viscosity eta, the fluid ``geometry`` (``unbounded`` or a plane boundary of
:func:`particles.geometry.names`, with ``viscosity_ratio`` for the geometries that take it; a model whose
continuum has bulk mobilities refuses a position-dependent one), kT [energy], self-propulsion speed ``v0``, forces:
``[physics.trap]``, ``force``, ``[physics.gravity]``, ``[physics.bottom_heavy]``, soft walls
``[physics.walls]``, and the tables of single models), ``[numerics]`` (``solver`` = steady | euler | imex |
adaptive, ``[numerics.grid]``, ``dt`` or ``tolerance``, ``t_end``), ``[ensemble]`` (particle ensemble),
``[compare]``, ``[closure]`` (``name = "ideal"``), ``[output]`` and ``[quick]`` (dotted-key overrides used by
``--quick``). :data:`SCHEMA` is the reference; ``smolu schema`` prints it. Every error names the dotted key
(``physics.kT``) and the allowed range. Units are those of the caller; ``mu_T = 1/(6 pi eta b)``,
``mu_R = 1/(8 pi eta b^3)`` (or the position-dependent ones of a plane boundary) come from the geometry
(:attr:`Study.geometry`, built once per study), never from the file.

Everything model-specific (which keys and tables a model reads, its grid, its model object, its initial
state, its particle ensemble) lives in the model's adapter (:mod:`smolu.app.adapters`); this module is
generic: :data:`SCHEMA` is the common schema completed by the adapters' declarations.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import inspect
import json
import math
import pathlib
import tomllib

import numpy as np

from . import adapters as _adapters
from .schema import INF as _INF, REQUIRED as _REQUIRED, Key, NotAvailableError, StudyError, key as _k

__all__ = ["StudyError", "NotAvailableError", "Study", "SCHEMA", "MODELS", "CLOSURES", "load_study", "parse_study",
           "load_closure_plugin",
           "schema_text", "build_fluid", "build_grid", "build_equation", "build_initial", "build_particle_fields",
           "ensemble_setup", "time_grid", "Key"]

#: the models a study may name: those with an adapter (:func:`smolu.app.adapters.names`)
MODELS = _adapters.names()
#: closures every model's ``[closure]`` table may name (``mean_field``: ``compare`` adds the hydrodynamic comparison
#: of :mod:`smolu.compare.hydro` where the model's adapter has one); a model whose continuum has a pair term
#: (``continuum_closures`` of its adapter) takes any registered closure (:func:`closures.names`), a user's own
#: through ``closure.plugin``
CLOSURES = ("ideal", "mean_field")
#: a key whose ``models``, ``length`` and ``default`` come from the adapters' ``keys`` declarations
_PER_MODEL = ("<per model>",)

_COMMON: dict = {
    "study": {
        "model": _k("str", "which Smoluchowski equation", _REQUIRED, choices=MODELS),
        "name": _k("str", "study name (default: the file name)"),
        "description": _k("str", "free text", ""),
    },
    "physics": {
        "radius": _k("float", "sphere radius b [length]", 1.0, gt=0, lt=_INF),
        "viscosity": _k("float", "fluid viscosity eta [force time/length^2]", 1 / (8 * math.pi), gt=0, lt=_INF),
        "kT": _k("float", "thermal energy [energy]", _REQUIRED, gt=0, lt=_INF),
        "geometry": _k("str", "the fluid geometry, one of particles.geometry.names(): unbounded (bulk fluid), or a "
                              "plane boundary z = 0 below the fluid z > 0: wall (no slip), free_surface (fluid-gas), "
                              "interface (fluid-fluid, with physics.viscosity_ratio); models with bulk mobilities "
                              "refuse a plane boundary", "unbounded"),
        "viscosity_ratio": _k("float", "viscosity ratio eta_2/eta_1 of the fluid below a fluid-fluid interface (0: "
                                     "free surface, inf: wall); only for the geometries that take it (interface)",
                              None, ge=0),
        "height": _k("float", "height h of a monolayer above a plane boundary (centres in the plane z = h, "
                              "h >= physics.radius): the in-plane geometry of particles (boundary).monolayer(h), with "
                              "the one-body mobilities mu_par(h), mu_rr_zz(h) and the image pair kernels; required by "
                              "an in-plane model with physics.geometry a plane boundary", None, gt=0, lt=_INF,
                    models=_PER_MODEL),
        "v0": _k("float", "self-propulsion speed, V^A = v0 p [length/time]", 0.0, ge=0, lt=_INF),
        "omega": _k("float", "self-rotation rate about the plane normal [1/time]", 0.0, gt=-_INF, lt=_INF,
                    models=_PER_MODEL),
        "torque": _k("float", "constant torque about the plane normal [force length]", 0.0, gt=-_INF, lt=_INF,
                     models=_PER_MODEL),
        "force": _k("floats", "constant force [force]", None, gt=-_INF, lt=_INF, models=_PER_MODEL),
        "orientation": _k("floats", "the fixed orientation p (normalised)", [0.0, 0.0, 1.0], gt=-_INF, lt=_INF,
                          models=_PER_MODEL),
        "trap": {
            "stiffness": _k("float", "harmonic trap stiffness k, F = -k (r - r_0) [force/length]", _REQUIRED,
                            gt=0, lt=_INF),
            "centre": _k("floats", "trap centre r_0 [length] (other models: the origin)", None, gt=-_INF, lt=_INF,
                         models=_PER_MODEL),
            "velocity": _k("floats", "a dragged trap: the centre moves as r_0 + velocity t [length/time]", None,
                           gt=-_INF, lt=_INF, models=_PER_MODEL),
            "switch_period": _k("float", "an on/off trap (Rex-Loewen): on during the first on_fraction of each "
                                "period, off for the rest [time]", None, gt=0, lt=_INF, models=_PER_MODEL),
            "on_fraction": _k("float", "fraction of each switch period during which the trap is on (default 0.5)",
                              None, gt=0, le=1, models=_PER_MODEL),
        },
        "gravity": {
            "weight": _k("float", "buoyant weight w, F = -w along the height (y in 2D, z in 3D) [force]", _REQUIRED,
                         gt=0, lt=_INF),
        },
        "bottom_heavy": {
            "T0": _k("float", "bottom-heavy torque T = T0 p x z_hat [force length]", _REQUIRED, gt=0, lt=_INF),
        },
        "walls": {
            "stiffness": _k("float", "stiffness k_w of the soft walls normal to the model's wall axis (y in the plane, "
                                     "z for a height model), F = k_w (low - y) below low, -k_w (y - high) above high "
                                     "[force/length]", _REQUIRED, gt=0, lt=_INF),
            "low": _k("float", "position of the lower soft wall [length]", _REQUIRED, gt=-_INF, lt=_INF),
            "high": _k("float", "position of the upper soft wall [length]", _REQUIRED, gt=-_INF, lt=_INF),
            "torque": _k("float", "aligning wall torque Gamma inside the soft walls [force length]", 0.0,
                         ge=0, lt=_INF, models=_PER_MODEL),
        },
        "slip": {
            "V2s": _k("float", "stresslet amplitude V0^(2s) (hydrodynamic ensembles and closures only) "
                               "[length/time]", 0.0, gt=-_INF, lt=_INF),
            "V3t": _k("float", "potential-dipole amplitude V0^(3t) (hydrodynamic ensembles only)", 0.0,
                      gt=-_INF, lt=_INF),
            "V3a": _k("float", "amplitude V0^(3a) (hydrodynamic ensembles only)", 0.0, gt=-_INF, lt=_INF),
            "V3s": _k("float", "amplitude V0^(3s) (hydrodynamic ensembles only)", 0.0, gt=-_INF, lt=_INF),
            "V4a": _k("float", "amplitude V0^(4a) (hydrodynamic ensembles only)", 0.0, gt=-_INF, lt=_INF),
        },
    },
    "numerics": {
        "solver": _k("str", "steady (direct sparse solve), euler (explicit, fixed dt, compiled), imex (implicit "
                            "diffusion), adaptive (error-controlled Euler)",
                     "steady", choices=("steady", "euler", "imex", "adaptive")),
        "scheme": _k("str", "face interpolation: central (order 2) or upwind (order 1, positive)", "central",
                     choices=("central", "upwind")),
        "t_end": _k("float", "end time of a time evolution [time]", None, gt=0, lt=_INF),
        "dt": _k("float", "time step [time] (euler: <= the explicit bound; imex: <= the advective bound; "
                          "default: half the bound)", None, gt=0, lt=_INF),
        "tolerance": _k("float", "error tolerance of the adaptive solver", 1e-4, gt=0, lt=1),
        "checkpoint_every": _k("int", "checkpoint the evolving state every this many steps (default: every "
                                      "saved frame)", None, ge=1),
        "grid": {
            "x": _k("floats", "x range [length]", None, gt=-_INF, lt=_INF, length=2, models=_PER_MODEL),
            "y": _k("floats", "y range [length]", None, gt=-_INF, lt=_INF, length=2, models=_PER_MODEL),
            "z": _k("floats", "height range [length]", None, gt=-_INF, lt=_INF, length=2, models=_PER_MODEL),
            "r_max": _k("float", "outer radius of the trap grid [length]", None, gt=0, lt=_INF, models=_PER_MODEL),
            "shape": _k("ints", "cells per axis", _REQUIRED, ge=3),
            "periodic": _k("bools", "periodic spatial axes (false: hard no-flux walls)", None, models=_PER_MODEL),
        },
        "initial": {
            "kind": _k("str", "initial density of a time evolution: uniform or gaussian", "gaussian",
                       choices=("uniform", "gaussian")),
            "width": _k("float", "standard deviation of the gaussian initial density [length]", 1.0, gt=0,
                        lt=_INF),
        },
    },
    "ensemble": {
        "realizations": _k("int", "number of independent realizations M", _REQUIRED, ge=2),
        "particles": _k("int", "particles per realization N", 1, ge=1),
        "steps": _k("int", "number of time steps", _REQUIRED, ge=1),
        "dt": _k("float", "time step [time]", _REQUIRED, gt=0, lt=_INF),
        "seed": _k("int", "root seed of the random streams", 0, ge=0),
        "sample_every": _k("int", "record moments every this many steps (default: steps // 10)", None, ge=1),
        "checkpoint_every": _k("int", "checkpoint every this many steps (default: sample_every)", None, ge=1),
        "hydrodynamics": _k("bool", "full hydrodynamic interactions (run_hydro_ensemble) instead of the "
                                    "compiled ideal path", False),
        "noise": _k("str", "Brownian noise of the hydrodynamic path", "lanczos", choices=("cholesky", "lanczos")),
        "start": _k("floats", "initial position of every particle [length] (default: the trap centre or the "
                              "origin; sedimentation: barometric heights above the wall)", None, gt=-_INF, lt=_INF,
                    length=3),
        "wall_stiffness": _k("float", "stiffness of the particles' soft wall replacing the continuum's hard wall "
                                      "at the bottom of the grid [force/length]", 300.0, gt=0, lt=_INF,
                             models=_PER_MODEL),
    },
    "compare": {
        "min_counts": _k("float", "cells with fewer expected particles are left out", 25.0, ge=0, lt=_INF),
    },
    "closure": {
        "name": _k("str", "pair closure of the BBGKY hierarchy (ideal: none; mean_field: compare also runs N "
                          "particles per trap with RPY hydrodynamics against the mean-field continuum; models whose "
                          "continuum has a pair term take any registered closure: closures.names(), or a user's own "
                          "registered by closure.plugin)", "ideal"),
        "plugin": _k("str", "a user's closure, \"package.module:Class\" or \"path/to/file.py:Class\": a subclass of "
                            "closures.registry.Closure with a class attribute name, registered on loading; then "
                            "closure.name = that name"),
        "n_particles": _k("int", "particles per trap N of the hydrodynamic comparison (models with a pair term: "
                                 "the number of particles, the mass of the density)", 2, ge=2),
        "realizations": _k("int", "realizations of the hydrodynamic ensemble", 10000, ge=2),
        "steps": _k("int", "relaxation steps of the hydrodynamic ensemble", 2500, ge=1),
        "dt": _k("float", "time step of the hydrodynamic ensemble [time]", 2e-3, gt=0, lt=_INF),
        "sample_every": _k("int", "steps between the samples averaged after relaxation", 100, ge=1),
        "samples": _k("int", "samples averaged after relaxation", 10, ge=1),
        "seed": _k("int", "root seed of the hydrodynamic ensemble", 0, ge=0),
    },
    "trust": {
        "accuracy": _k("float", "largest accepted relative error of a continuum result: against an exact value where one "
                                "holds, else the Richardson estimate from a grid coarser by 2 (smolu.trust)", 0.01,
                       gt=0, lt=_INF),
        "edge_mass": _k("float", "largest accepted fraction of the mass in the last cell layer at a box edge that is not "
                                 "a physical wall", 1e-3, gt=0, le=1),
        "cells_per_length": _k("float", "fewest cells across each physical length (persistence length, trap width, "
                                        "sedimentation length, wall layer)", 2.0, gt=0, lt=_INF),
        "standard_errors": _k("float", "largest accepted particle-vs-continuum (or particle-vs-exact) difference in "
                                       "standard errors", 5.0, gt=0, lt=_INF),
        "relaxation": _k("float", "largest accepted drift of the particles' moments over the second half of the run, "
                                  "in standard errors", 3.0, gt=0, lt=_INF),
    },
    "output": {
        "folder": _k("str", "results folder (relative to the working directory; default results/<name>)"),
        "frames": _k("int", "frames of a time evolution saved to the field file (plus the initial one)", 10,
                     ge=1),
        "fields": _k("bool", "write continuum fields (fields.h5, py-pde FileStorage)", True),
        "figures": _k("bool", "write PNG figures", True),
        "movie": _k("bool", "write movie.mp4 of a time evolution (needs imageio-ffmpeg)", False),
    },
}
_COMMON_OPTIONAL = {("physics", "trap"), ("physics", "gravity"), ("physics", "bottom_heavy"), ("physics", "walls"),
                    ("physics", "slip"), ("ensemble",), ("compare",)}


def _node(schema: dict, dotted: str):
    parts = dotted.split(".")
    node = schema
    for p in parts[:-1]:
        node = node.setdefault(p, {})
    return node, parts[-1]


def _build_schema():
    """:data:`SCHEMA` and the optional tables: the common keys completed by every adapter's declarations
    (``keys``: which model uses a per-model key, with its length, default and doc; ``new_keys``/``new_tables``:
    keys only one model has; the shape length of each model; the models of each solver)."""
    def tables(spec):  # copy the tables, share the (frozen) keys: REQUIRED must stay the same object
        return {k: tables(v) if isinstance(v, dict) else v for k, v in spec.items()}

    schema = tables(_COMMON)
    optional = set(_COMMON_OPTIONAL)
    ads = _adapters.adapters()
    for ad in ads:
        for dotted, k in ad.new_keys.items():
            node, leaf = _node(schema, dotted)
            if leaf in node:
                raise ValueError(f"adapter {ad.name!r} redefines the key {dotted}")
            node[leaf] = dataclasses.replace(k, models=(ad.name,))
        optional |= {tuple(t.split(".")) for t in ad.new_tables}

    def complete(spec, path):
        for name, k in spec.items():
            dotted = f"{path}.{name}" if path else name
            if isinstance(k, dict):
                complete(k, dotted)
            elif k.models == _PER_MODEL:
                users = [ad for ad in ads if dotted in ad.keys]
                decl = {ad.name: ad.keys[dotted] for ad in users}
                lengths = {m: d["length"] for m, d in decl.items() if "length" in d}
                defaults = {m: d["default"] for m, d in decl.items() if "default" in d}
                docs = [f"{m}: {d['doc']}" for m, d in decl.items() if "doc" in d]
                length = k.length
                if lengths:  # one length for every model that uses the key, else a length per model
                    same = len(lengths) == len(users) and len(set(lengths.values())) == 1
                    length = next(iter(lengths.values())) if same else lengths
                spec[name] = dataclasses.replace(
                    k, models=tuple(decl), length=length, default=defaults if defaults else k.default,
                    doc=k.doc + (f" ({'; '.join(docs)})" if docs else ""))

    complete(schema, "")
    g = schema["numerics"]["grid"]
    g["shape"] = dataclasses.replace(
        g["shape"], length={ad.name: ad.shape_length for ad in ads},
        doc=g["shape"].doc + ": " + ", ".join(f"{ad.name} {ad.shape_doc}" for ad in ads))
    st = schema["study"]
    st["model"] = dataclasses.replace(st["model"], doc=st["model"].doc + ": " + ", ".join(
        f"{ad.name} {ad.doc}" for ad in ads))
    nu = schema["numerics"]
    evolving = [ad.name for ad in ads if len(ad.solvers) > 1]
    nu["solver"] = dataclasses.replace(nu["solver"], doc=nu["solver"].doc + f"; time evolution: {', '.join(evolving)}")
    return schema, optional


SCHEMA, _OPTIONAL_TABLES = _build_schema()
_PHYSICS_TABLES = tuple(k for k, v in SCHEMA["physics"].items() if isinstance(v, dict))
_KINDS = {"float": "a number", "int": "an integer", "bool": "true or false", "str": "a string",
          "floats": "an array of numbers", "ints": "an array of integers", "bools": "an array of booleans"}


@dataclasses.dataclass
class Study:
    """A validated study: ``data`` (every table with defaults filled in), the TOML ``text`` it came from, its
    ``path`` and the ``overrides`` applied (dotted key -> value). :attr:`geometry` is built once and shared by
    everything the study builds (model, ensemble, comparisons)."""

    data: dict
    text: str = ""
    path: pathlib.Path | None = None
    overrides: dict = dataclasses.field(default_factory=dict)
    _geometry: object = dataclasses.field(default=None, repr=False, compare=False)

    @property
    def name(self) -> str:
        return self.data["study"]["name"]

    @property
    def model(self) -> str:
        return self.data["study"]["model"]

    @property
    def adapter(self):
        """The model's adapter (:mod:`smolu.app.adapters`)."""
        return _adapters.get(self.model)

    @property
    def geometry(self):
        """The fluid geometry of ``physics.geometry`` (default :class:`particles.Unbounded`) with ``physics.radius``,
        ``physics.viscosity`` (and ``physics.viscosity_ratio`` for the geometries that take it), built on first use
        and cached; the mobilities of every part of the study come from it."""
        if self._geometry is None:
            ph = self.data["physics"]
            cls = _geometry_class(ph.get("geometry") or "unbounded")
            kw = {"viscosity_ratio": ph["viscosity_ratio"]} if _takes_viscosity_ratio(cls) else {}
            geo = cls(radius=ph["radius"], viscosity=ph["viscosity"], **kw)
            if ph.get("height") is not None:  # a monolayer at z = h above the plane boundary
                geo = geo.monolayer(ph["height"])
            self._geometry = geo
        return self._geometry

    def __getitem__(self, key: str):
        return self.data[key]

    def get(self, dotted: str, default=None):
        node = self.data
        for part in dotted.split("."):
            if not isinstance(node, dict) or part not in node:
                return default
            node = node[part]
        return node

    def has(self, table: str) -> bool:
        return self.get(table) is not None

    def physics_json(self) -> str:
        """Canonical JSON of what defines the computed numbers (the study less the analysis-only tables ``output``,
        ``quick``, ``trust`` and ``compare``): a results folder resumes (or re-analyses) only for the same value."""
        d = {k: v for k, v in self.data.items() if k not in ("output", "quick", "trust", "compare")}
        d["study"] = {"model": self.model}
        d["frames"] = self.data["output"]["frames"]  # cuts a time evolution into chunks
        return json.dumps(d, sort_keys=True)


# ---------------------------------------------------------------------------------------------- validation
def _suggest(name: str, options) -> str:
    """`` (did you mean 'x'?)`` for the closest option (case-insensitive), or ''."""
    lower = {o.lower(): o for o in options}
    close = difflib.get_close_matches(name.lower(), list(lower), n=1)
    return f" (did you mean {lower[close[0]]!r}?)" if close else ""


def _fmt_range(name, key: Key) -> str:
    lo = f"{key.gt:g} < " if key.gt is not None else (f"{key.ge:g} <= " if key.ge is not None else "")
    hi = f" < {key.lt:g}" if key.lt is not None else (f" <= {key.le:g}" if key.le is not None else "")
    return f"{lo}{name}{hi}".replace("-inf < ", "").replace(" < inf", "") if (lo or hi) else ""


def _check_scalar(value, kind, key: Key, path, errors):
    leaf = path.rsplit(".", 1)[-1]
    if kind == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            errors.append(f"{path} must be {_KINDS['float']}, got {value!r}")
            return None
        value = float(value)
        if math.isnan(value):
            errors.append(f"{path} must not be NaN")
            return None
    elif kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            errors.append(f"{path} must be {_KINDS['int']}, got {value!r}")
            return None
    elif kind == "bool":
        if not isinstance(value, bool):
            errors.append(f"{path} must be {_KINDS['bool']}, got {value!r}")
            return None
        return value
    elif kind == "str":
        if not isinstance(value, str):
            errors.append(f"{path} must be {_KINDS['str']}, got {value!r}")
            return None
        if key.choices is not None and value not in key.choices:
            hint = _suggest(value, key.choices)
            errors.append(f"{path} = {value!r} is not allowed: choose one of {', '.join(key.choices)}{hint}")
            return None
        return value
    bad = ((key.gt is not None and not value > key.gt) or (key.ge is not None and not value >= key.ge)
           or (key.lt is not None and not value < key.lt) or (key.le is not None and not value <= key.le))
    if bad or (kind == "float" and math.isinf(value) and (key.lt == _INF or key.gt == -_INF)):
        errors.append(f"{path} = {value!r} is out of range: allowed {_fmt_range(leaf, key)}")
        return None
    return value


def _check(value, key: Key, path: str, model: str | None, errors: list):
    if key.kind in ("floats", "ints", "bools"):
        if not isinstance(value, list):
            errors.append(f"{path} must be {_KINDS[key.kind]}, got {value!r}")
            return None
        length = key.length.get(model) if isinstance(key.length, dict) else key.length
        if length is not None and len(value) != length:
            errors.append(f"{path} must have {length} entries{f' for model {model!r}' if model else ''}, "
                          f"got {len(value)}")
            return None
        out = [_check_scalar(v, key.kind[:-1], key, f"{path}[{i}]", errors) for i, v in enumerate(value)]
        return None if any(o is None for o in out) else out
    return _check_scalar(value, key.kind, key, path, errors)


def _walk(schema: dict, raw: dict, path: str, model: str | None, errors: list) -> dict:
    out = {}
    for name in raw:
        if name not in schema:
            here = f"{path}.{name}" if path else name
            hint = _suggest(name, schema)
            where = f"[{path}]" if path else "the top level"
            errors.append(f"unknown key {here}{hint}; valid keys in {where}: {', '.join(schema)}")
    for name, spec in schema.items():
        here = f"{path}.{name}" if path else name
        if isinstance(spec, dict):
            sub = raw.get(name)
            if sub is None:
                table = tuple(here.split("."))
                out[name] = None if table in _OPTIONAL_TABLES else _walk(spec, {}, here, model, errors)
            elif not isinstance(sub, dict):
                errors.append(f"{here} must be a table ([{here}]), got {sub!r}")
            else:
                out[name] = _walk(spec, sub, here, model, errors)
            continue
        if name in raw:
            if spec.models is not None and model is not None and model not in spec.models:
                errors.append(f"{here} is not used by model {model!r} (only by {', '.join(spec.models)})")
                continue
            out[name] = _check(raw[name], spec, here, model, errors)
        else:
            default = spec.default
            if isinstance(default, dict):
                default = default.get(model)
            if default is _REQUIRED:
                errors.append(f"missing key {here} ({spec.doc})")
                default = None
            elif spec.models is not None and model is not None and model not in spec.models:
                default = None
            out[name] = copy.deepcopy(default)
    return out


def _geometry_class(name: str):
    """The registered geometry class ``name`` (:func:`particles.geometry.get`)."""
    import particles  # noqa: F401  (registers every geometry)
    from particles import geometry

    return geometry.get(name)


def _takes_viscosity_ratio(cls) -> bool:
    return "viscosity_ratio" in inspect.signature(cls).parameters


def _geometry_rules(d: dict, ad, errors: list) -> None:
    """``physics.geometry`` names a registered geometry; ``physics.viscosity_ratio`` is given exactly to the
    geometries whose constructor takes it; a position-dependent geometry (``uniform = False``) only for a model
    that uses it (``nonuniform_geometry`` of the model class), never silently replaced by bulk mobilities."""
    import particles  # noqa: F401
    from particles import geometry

    ph = d["physics"]
    name, ratio = ph["geometry"], ph["viscosity_ratio"]
    valid = geometry.names()
    if name not in valid:
        errors.append(f"physics.geometry = {name!r} is not a known geometry: choose one of {', '.join(valid)}"
                      f"{_suggest(name, valid)}")
        return
    cls = geometry.get(name)
    if "box" in __import__("inspect").signature(cls).parameters:
        usable = [n for n in valid if "box" not in __import__("inspect").signature(geometry.get(n)).parameters]
        errors.append(f"physics.geometry = {name!r} (a periodic box) is not available in study files yet (no "
                      f"physics.box key): build particles.Periodic(radius, viscosity, box) in Python, or choose one "
                      f"of {', '.join(usable)}")
        return
    takers = [n for n in valid if _takes_viscosity_ratio(geometry.get(n))]
    if _takes_viscosity_ratio(cls):
        if ratio is None:
            errors.append(f"missing key physics.viscosity_ratio (eta_2/eta_1 >= 0, inf allowed) needed by "
                          f"physics.geometry = {name!r}")
    elif ratio is not None:
        errors.append(f"physics.viscosity_ratio is used only by physics.geometry = {' or '.join(map(repr, takers))}, "
                      f"not by {name!r}: remove it")
    height = ph.get("height")
    plane = hasattr(cls, "monolayer")
    inplane = getattr(ad.model_class, "inplane_geometry", False)
    if height is not None:
        if not plane:
            errors.append(f"physics.height (a monolayer above a plane boundary) needs physics.geometry = one of "
                          f"{', '.join(n for n in valid if hasattr(geometry.get(n), 'monolayer'))}, got {name!r}")
            return
        if height < ph["radius"]:
            errors.append(f"physics.height = {height!r} puts the centres below the sphere radius: allowed "
                          f"physics.height >= physics.radius = {ph['radius']!r} (the sphere must not cross z = 0)")
        return
    if plane and inplane:
        errors.append(f"missing key physics.height: model {ad.name!r} moves in a plane, so physics.geometry = "
                      f"{name!r} needs the height h >= physics.radius of that plane above the boundary")
        return
    if not cls.uniform and not getattr(ad.model_class, "nonuniform_geometry", False):
        users = [a.name for a in _adapters.adapters() if getattr(a.model_class, "nonuniform_geometry", False)]
        errors.append(f"physics.geometry = {name!r} (position-dependent mobilities) is not available for model "
                      f"{ad.name!r}, whose continuum uses the bulk mobilities mu_T, mu_R; models that take it: "
                      f"{', '.join(users) or 'none'}")


def load_closure_plugin(spec: str):
    """Import ``"module:Class"`` or ``"file.py:Class"`` and register the class (a subclass of
    :class:`closures.registry.Closure`) under its ``name``; returns the class. ValueError naming the problem."""
    import importlib
    import importlib.util

    from closures import registry

    if not isinstance(spec, str) or ":" not in spec:
        raise ValueError(f"closure.plugin must be \"module:Class\" or \"path/to/file.py:Class\", got {spec!r}")
    where, cls_name = spec.rsplit(":", 1)
    try:
        if where.endswith(".py"):
            path = pathlib.Path(where)
            if not path.is_file():
                raise ValueError(f"closure.plugin: file {where} does not exist")
            mod_spec = importlib.util.spec_from_file_location(f"smolu_closure_plugin_{path.stem}", path)
            module = importlib.util.module_from_spec(mod_spec)
            mod_spec.loader.exec_module(module)
        else:
            module = importlib.import_module(where)
    except ValueError:
        raise
    except Exception as e:  # noqa: BLE001 - any import failure of a user's file is reported as such
        raise ValueError(f"closure.plugin = {spec!r}: importing {where} failed: {type(e).__name__}: {e}") from None
    cls = getattr(module, cls_name, None)
    if not (isinstance(cls, type) and issubclass(cls, registry.Closure)):
        raise ValueError(f"closure.plugin = {spec!r}: {cls_name} in {where} is not a subclass of "
                         "closures.registry.Closure")
    have = registry.closure_class(cls.name) if cls.name in registry.names() else None
    if have is not None and (have.__module__, have.__qualname__) != (cls.__module__, cls.__qualname__):
        raise ValueError(f"closure.plugin = {spec!r}: the name {cls.name!r} is taken by a registered closure; give "
                         "the class another name")
    return registry.register(cls)


def _closure_rules(d: dict, ad, errors: list) -> None:
    """``closure.plugin`` loads; ``closure.name`` is registered; a closure beyond ideal/mean_field only for a model
    whose continuum has a pair term."""
    from closures import registry

    cl = d["closure"]
    if cl.get("plugin") is not None:
        try:
            load_closure_plugin(cl["plugin"])
        except ValueError as e:
            errors.append(str(e))
            return
    name = cl["name"]
    valid = registry.names()
    if name not in valid:
        errors.append(f"closure.name = {name!r} is not a registered closure: choose one of {', '.join(valid)}"
                      f"{_suggest(name, valid)} (or load your own with closure.plugin)")
    elif name not in CLOSURES and not getattr(ad, "continuum_closures", False):
        users = [a.name for a in _adapters.adapters() if getattr(a, "continuum_closures", False)]
        errors.append(f"closure.name = {name!r}: model {ad.name!r} takes only {' or '.join(map(repr, CLOSURES))} "
                      f"(its continuum has no pair term from a study file); models that take any closure: "
                      f"{', '.join(users) or 'none'}")


def _model_rules(d: dict, errors: list) -> None:
    """Cross-key rules: which forces and grids each model understands (its adapter's declarations), the solver
    constraints, and the adapter's own rules (:meth:`smolu.app.adapters.Adapter.rules`)."""
    model = d["study"]["model"]
    ad = _adapters.get(model)
    ph, nu, grid = d["physics"], d["numerics"], d["numerics"]["grid"]
    _geometry_rules(d, ad, errors)
    _closure_rules(d, ad, errors)
    allowed = ad.tables
    for table in _PHYSICS_TABLES:
        if table in ("slip",):
            continue
        if ph.get(table) is not None and table not in allowed:
            errors.append(f"[physics.{table}] is not part of model {model!r} (it understands: "
                          f"{', '.join(sorted(allowed)) or 'none'})")
    for table, what in ad.required_tables.items():
        if ph.get(table) is None:
            errors.append(f"model {model!r} needs [physics.{table}] ({what})")
    for key in ad.grid_keys:
        if key in grid and grid[key] is None:
            errors.append(f"missing key numerics.grid.{key} (needed by model {model!r})")
    for key in ("x", "y", "z"):
        rng = grid.get(key)
        if rng is not None and not rng[0] < rng[1]:
            errors.append(f"numerics.grid.{key} = {rng} must be increasing: {key}[0] < {key}[1]")
    walls = ph.get("walls")
    if walls is not None:
        if walls["low"] is not None and walls["high"] is not None and not walls["low"] < walls["high"]:
            errors.append(f"physics.walls.low = {walls['low']} must be < physics.walls.high = {walls['high']}")
    if nu["solver"] != "steady":
        if nu["solver"] not in ad.solvers:
            have = [repr(a.name) for a in _adapters.adapters() if nu["solver"] in a.solvers]
            which = ("model " if len(have) == 1 else "models ") + ", ".join(have)
            errors.append(f"numerics.solver = {nu['solver']!r} is available for {which} only; model "
                          f"{model!r} has the direct steady solver (solver = \"steady\")")
        if nu["t_end"] is None:
            errors.append(f"missing key numerics.t_end (end time of the {nu['solver']} evolution, > 0)")
    ad.rules(d, errors)


def validate(raw: dict, *, name: str | None = None) -> dict:
    """Check a parsed study dict against :data:`SCHEMA` and the model rules; return it with defaults.

    Raises:
        StudyError: listing every problem, each naming its dotted key and the allowed values.
    """
    errors: list[str] = []
    if not isinstance(raw, dict):
        raise StudyError("a study must be a TOML table")
    raw = dict(raw)
    quick = raw.pop("quick", None)
    model = raw.get("study", {}).get("model") if isinstance(raw.get("study"), dict) else None
    model = model if model in MODELS else None
    data = _walk(SCHEMA, raw, "", model, errors)
    if quick is not None and not isinstance(quick, dict):
        errors.append(f"[quick] must be a table of dotted keys, got {quick!r}")
    if not errors:
        if data["study"]["name"] is None:
            data["study"]["name"] = name or data["study"]["model"]
        _model_rules(data, errors)
    if errors:
        raise StudyError("; ".join(errors))
    data["quick"] = quick or {}
    return data


def _set_dotted(raw: dict, dotted: str, value) -> None:
    parts = dotted.split(".")
    node = raw
    for p in parts[:-1]:
        nxt = node.setdefault(p, {})
        if not isinstance(nxt, dict):
            raise StudyError(f"cannot set {dotted}: {p} is not a table")
        node = nxt
    node[parts[-1]] = value


def parse_value(text: str):
    """A command-line override value in TOML syntax (``2``, ``1e-3``, ``[24, 24, 12]``, ``true``); anything
    that is not TOML is taken as a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_study(text: str, *, name: str | None = None, path=None, overrides: dict | None = None,
                quick: bool = False) -> Study:
    """Parse and validate TOML ``text``; ``quick`` applies the file's ``[quick]`` overrides first, then
    ``overrides`` (dotted key -> value) are applied."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        where = f"{path}: " if path else ""
        raise StudyError(f"{where}not valid TOML: {e}") from None
    applied = {}
    if quick:
        q = raw.get("quick", {})
        if not isinstance(q, dict):
            raise StudyError(f"[quick] must be a table of dotted keys, got {q!r}")
        applied.update(q)
    applied.update(overrides or {})
    for k, v in applied.items():
        _set_dotted(raw, k, v)
    data = validate(raw, name=name)
    for k in data["quick"]:  # the quick table must name real keys even when it is not applied
        node = SCHEMA
        for part in k.split("."):
            node = node.get(part) if isinstance(node, dict) else None
        if not isinstance(node, Key):
            raise StudyError(f"[quick] key {k!r} does not name a key of the study (e.g. \"ensemble.realizations\")")
    return Study(data, text, None if path is None else pathlib.Path(path), applied)


def load_study(path, *, overrides: dict | None = None, quick: bool = False) -> Study:
    """Read, parse and validate a study file (``name`` defaults to the file name without ``.toml``)."""
    p = pathlib.Path(path)
    if not p.is_file():
        raise StudyError(f"study file {p} does not exist")
    try:
        text = p.read_text()
    except UnicodeDecodeError:
        raise StudyError(f"study file {p} is not a text file") from None
    try:
        return parse_study(text, name=p.stem, path=p, overrides=overrides, quick=quick)
    except StudyError as e:
        raise StudyError(f"{p.name}: {e}") from None


def schema_text() -> str:
    """Every key with its type, default, allowed range and meaning (for ``smolu schema``)."""
    lines = []

    def rec(spec, path):
        keys = [(k, v) for k, v in spec.items() if not isinstance(v, dict)]
        if keys:
            lines.append(f"[{path}]")
        for k, v in keys:
            rng = _fmt_range(k, v) or (f"one of {', '.join(v.choices)}" if v.choices else "")
            default = "required" if v.default is _REQUIRED else f"default {json.dumps(v.default)}"
            models = f" (models: {', '.join(v.models)})" if v.models else ""
            lines.append(f"  {k} ({v.kind}; {default}{'; ' + rng if rng else ''}){models}: {v.doc}")
        for k, v in spec.items():
            if isinstance(v, dict):
                rec(v, f"{path}.{k}" if path else k)

    rec(SCHEMA, "")
    lines.append("[quick]\n  dotted keys (\"ensemble.realizations\" = 2000) applied by --quick")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------- builders
def build_fluid(study: Study):
    """The geometry of the study (:attr:`Study.geometry`, built once)."""
    return study.geometry


def build_grid(study: Study):
    """The py-pde grid of the model (its adapter's :meth:`~smolu.app.adapters.Adapter.grid`)."""
    return study.adapter.grid(study)


def build_equation(study: Study):
    """The model object of the study (its adapter's ``build_model``), its errors re-raised with the study keys."""
    try:
        return study.adapter.build_model(study)
    except ValueError as e:
        raise StudyError(f"[physics] of model {study.model!r}: {e}") from None


def time_grid(study: Study, equation, grid) -> dict:
    """Steps of a time evolution: ``frames`` saved frames, ``steps_per_frame`` solver steps of ``dt`` each
    (``dt`` shortened so that frames * steps_per_frame * dt = t_end), ``checkpoint_every`` steps.

    The explicit bound (euler: ``equation.stable_dt``, imex: ``equation.advection_dt``) is checked here,
    before anything runs. The adaptive solver takes one step per frame (its own substeps inside)."""
    nu = study["numerics"]
    solver, t_end = nu["solver"], nu["t_end"]
    frames = study["output"]["frames"]
    if solver == "adaptive":
        return dict(frames=frames, steps_per_frame=1, dt=t_end / frames, checkpoint_every=1,
                    total=frames)
    bound = equation.stable_dt(grid) if solver == "euler" else equation.advection_dt(grid)
    what = "explicit stability bound" if solver == "euler" else "advective stability bound of the IMEX step"
    dt = nu["dt"] if nu["dt"] is not None else 0.5 * bound
    if dt > bound:
        raise StudyError(f"numerics.dt = {dt:g} exceeds the {what} of this grid and PDE: allowed "
                         f"0 < dt <= {bound:.4g}")
    per = max(1, int(math.ceil(t_end / frames / dt - 1e-9)))
    total = per * frames
    every = nu["checkpoint_every"] or per
    return dict(frames=frames, steps_per_frame=per, dt=t_end / total, checkpoint_every=every, total=total)


def build_initial(study: Study, grid):
    """Initial state (unit mass) of a time evolution (the adapter's ``initial_state``)."""
    return study.adapter.initial_state(study, grid)


def build_particle_fields(study: Study):
    """The body forces of the particle ensemble (:mod:`particles.fields`) and the plane of motion
    (normal vector or None for 3D), from the adapter; NotAvailableError where the model has no ensemble."""
    return study.adapter.particle_fields(study)


def ensemble_setup(study: Study) -> dict:
    """Keyword arguments of :func:`particles.brownian.run_ideal_ensemble` / ``run_hydro_ensemble`` (less
    ``n_steps``, checkpoint and sampling), with the initial positions and orientations (random, in the plane
    for 2D, drawn from ``ensemble.seed``) and the study's geometry."""
    ens = study["ensemble"]
    if ens is None:
        raise StudyError("the study has no [ensemble] table (realizations, steps, dt)")
    ad = study.adapter
    nonuniform = not getattr(study.geometry, "uniform", True)
    if nonuniform and not getattr(ad, "nonuniform_ensembles", False):
        raise NotAvailableError(f"particle ensembles with physics.geometry = {study['physics']['geometry']!r} are not "
                                f"available for model {study.model!r} (remove [ensemble] or use physics.geometry = "
                                "\"unbounded\")")
    fields, plane = ad.particle_fields(study)
    ph = study["physics"]
    n = ens["particles"]
    start = ens["start"]
    rng = np.random.default_rng(np.random.SeedSequence([ens["seed"], 7]))
    m = ens["realizations"]
    heights = None
    if start is None:
        start, heights = ad.ensemble_start(study, rng, m, n)
    if plane is not None:
        th = rng.uniform(0, 2 * np.pi, size=(m, n))
        ori = np.stack([np.cos(th), np.sin(th), np.zeros_like(th)], -1)
    else:
        v = rng.normal(size=(m, n, 3))
        ori = v / np.linalg.norm(v, axis=-1, keepdims=True)
    pos = np.broadcast_to(np.asarray(start, float), (m, n, 3)).copy()
    if heights is not None:
        pos[..., 2] = heights
    if n > 1 and ens["hydrodynamics"]:
        pos = pos + 4 * ph["radius"] * np.arange(n)[None, :, None] * np.array([1.0, 0, 0])
    kw = dict(fluid=study.geometry, positions=pos, orientations=ori, realizations=m, kT=ph["kT"],
              dt=ens["dt"], seed=ens["seed"], fields=fields, plane=plane)
    # omega: the self-rotation rate (about the plane normal in 2D), Omega^A, not a torque
    kw.update(v0=ph["v0"], omega=ph.get("omega") or 0.0)
    if ens["hydrodynamics"]:
        kw.update(slip={k: v for k, v in (ph["slip"] or {}).items() if v}, noise=ens["noise"])
    elif nonuniform and any((ph["slip"] or {}).values()):
        # the ideal kind next to a plane boundary: each lone swimmer moves and turns by the image of its slip flow
        from particles.brownian import ensemble as _ensemble

        if "slip" not in inspect.signature(_ensemble.run_ideal_ensemble).parameters:
            raise NotAvailableError("[physics.slip] in an ideal ensemble above a plane boundary needs "
                                    "particles.brownian.ensemble.run_ideal_ensemble(slip=...), not there yet")
        kw.update(slip={k: v for k, v in ph["slip"].items() if v})
    return kw
