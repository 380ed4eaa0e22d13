"""The application layer knows no model by name: every model is reached through its adapter
(smolu/app/adapters/), the adapters and the model registry list the same models, results.py and plots.py do not
import each other, importing the figures leaves matplotlib's backend alone, and a study builds its geometry once."""

import ast
import pathlib
import re
import subprocess
import sys

import pytest

import smolu.models
from smolu.app import adapters

ROOT = pathlib.Path(__file__).parents[3]
SMOLU = ROOT / "smolu"
ALLOWED = (SMOLU / "models", SMOLU / "app" / "adapters")


def _docstrings(tree) -> set:
    """ids of the Constant nodes that are docstrings (of the module, classes and functions)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                out.add(id(body[0].value))
    return out


def model_name_literals(source: str, names) -> list:
    """``(line, text)`` of every string constant (f-string parts included, docstrings excluded) of ``source``
    that names one of ``names`` as a word."""
    tree = ast.parse(source)
    docs = _docstrings(tree)
    pattern = re.compile(r"\b(" + "|".join(map(re.escape, names)) + r")\b")
    return [(node.lineno, node.value) for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs
            and pattern.search(node.value)]


def test_the_scanner_finds_a_model_name():
    """The scan below can fail: it sees plain literals, f-string parts and tuples, and skips docstrings."""
    src = 'def f(m):\n    """abp2d in a docstring is documentation."""\n    return m == "abp2d" or f"model {m} abp2d"\n' \
          'X = ("height3d",)\nY = "abp2dx"\n'
    found = model_name_literals(src, ["abp2d", "height3d"])
    assert sorted(line for line, _ in found) == [3, 3, 4]


def test_no_model_name_literal_outside_the_models_and_the_adapters():
    names = adapters.names()
    bad = []
    for path in sorted(SMOLU.rglob("*.py")):
        if any(path.is_relative_to(a) for a in ALLOWED):
            continue
        bad += [f"{path.relative_to(ROOT)}:{line}: {text!r}" for line, text in
                model_name_literals(path.read_text(), names)]
    assert not bad, "model names outside smolu/models and smolu/app/adapters:\n" + "\n".join(bad)


def test_every_registered_model_has_an_adapter_and_vice_versa():
    assert set(adapters.names()) == set(smolu.models.names())
    for name in adapters.names():
        ad = adapters.get(name)
        assert ad.name == name and ad.model_class is smolu.models.get(name)
    with pytest.raises(ValueError, match="valid models: abp2d"):
        adapters.get("abp3d")


def _imports(path) -> set:
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            mod = "." * node.level + (node.module or "")
            out |= {mod} | {f"{mod}.{a.name}" if node.module else f"{mod}{a.name}" for a in node.names}
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
    return out


def test_results_and_plots_do_not_import_each_other():
    app = SMOLU / "app"
    assert not {".plots", "smolu.app.plots"} & _imports(app / "results.py")
    assert not {".results", "smolu.app.results"} & _imports(app / "plots.py")


def test_importing_the_figures_leaves_the_backend_alone():
    code = ("import matplotlib; matplotlib.use('svg'); import smolu.app.plots, smolu.app.cli, smolu.app.results; "
            "from smolu.app import plots; plots.subplots(1, 2); print(matplotlib.get_backend())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "svg"
    assert "pyplot" not in _imports(SMOLU / "app" / "plots.py")


def test_a_compare_builds_the_geometry_once(tmp_path, monkeypatch):
    """``smolu compare`` of a study builds one Unbounded and hands it to the model, the ensemble and the
    comparison (the mobilities come from it)."""
    import particles
    from smolu.app.cli import main
    from smolu.app.study import ensemble_setup, load_study

    built = []
    real = particles.Unbounded.__init__

    def counting(self, *a, **k):
        built.append(self)
        real(self, *a, **k)

    monkeypatch.setattr(particles.Unbounded, "__init__", counting)
    study = ROOT / "examples" / "studies" / "height3d_sedimentation.toml"
    assert main(["compare", str(study), "--quick", "--out", str(tmp_path), "-q", "--no-figures"]) == 0
    assert len(built) == 1
    st = load_study(study, quick=True)
    assert ensemble_setup(st)["fluid"] is st.geometry is st.geometry
