"""Architecture: particles imports neither closures nor smolu; the README example runs."""

import ast
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _imports(package: str) -> set[str]:
    names = set()
    for path in (ROOT / package).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return names


def test_dependency_direction():
    assert not _imports("particles") & {"closures", "smolu"}
    assert "smolu" not in _imports("closures")


def test_flow_example_writes_its_results(tmp_path):
    script = ROOT / "examples" / "flow_pusher_puller_unbounded.py"
    out = subprocess.run([sys.executable, str(script), "--out", str(tmp_path)], capture_output=True, text=True,
                         timeout=600, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "flow_pusher_puller.png").stat().st_size > 10_000
    summary = (tmp_path / "flow_pusher_puller.txt").read_text()
    # a free squirmer with B1 = 1 swims at 2 B1/3; contractile: equator pressure above the pole's
    assert "V = [0.0, 0.0, 0.666667]" in summary
    line = [s for s in summary.splitlines() if s.startswith("contractile")][0]
    pole, eq = (float(line.split(k)[1].split(",")[0]) for k in ("pole ", "equator "))
    assert eq > pole


def test_main_job_example_runs_and_agrees(tmp_path):
    script = ROOT / "examples" / "abp_trap_particles_vs_continuum.py"
    out = subprocess.run([sys.executable, str(script), "--out", str(tmp_path), "--realizations", "20000"],
                         capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "abp_trap_particles_vs_continuum.png").stat().st_size > 10_000
    line = [s for s in (tmp_path / "abp_trap_particles_vs_continuum.txt").read_text().splitlines()
            if s.startswith("c(x, y)")][0]
    chi2 = float(line.split("chi2/dof = ")[1].split()[0])
    cells = int(line.split("over ")[1].split()[0])
    assert chi2 < 1 + 5 * (2 / cells) ** 0.5


def test_readme_python_examples_run():
    """Every ```python block of the README runs (in order, sharing a namespace)."""
    text = (ROOT / "README.md").read_text()
    blocks = [b.split("```", 1)[0] for b in text.split("```python\n")[1:]]
    assert len(blocks) >= 2
    ns: dict = {}
    for code in blocks:
        exec(compile(code, "README.md", "exec"), ns)  # noqa: S102 - our own documentation
    r2, se = ns["bd"].estimators.moments(ns["state"].positions, ns["state"].orientations)["r2"]
    assert abs(r2 - 19 / 6) < 5 * se  # the README's claim: exact 3.1667
