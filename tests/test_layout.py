"""Architecture: particles imports neither closures nor smolu; hydrodynamic formulas live in the geometry modules
only; the README example runs."""

import ast
import io
import os
import pathlib
import re
import subprocess
import sys
import tokenize

import pytest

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


#: modules allowed to write hydrodynamic formulas: the geometries and their kernels (docs/architecture.md, section 1)
GEOMETRY_MODULES = ("particles/geometry.py", "particles/unbounded.py", "particles/_unbounded_kernels.py",
                    "particles/plane.py", "particles/_plane_kernels.py", "particles/_wall_kernels.py",
                    "particles/periodic.py", "particles/_periodic_ewald.py", "particles/_periodic_kernels.py",
                    "particles/greens/", "particles/linear_system/")
#: signatures of the RPY mobilities, the in-plane drift, the slip pair velocities and the pressure constants
MOBILITY_SIGNATURES = (
    r"\b[68]\s*\*\s*(np|math)\.pi\s*\*\s*eta",  # 1/(6 pi eta b), 1/(8 pi eta r), 1/(8 pi eta b^3)
    r"\b(16|64)\s*\*\s*(np|math)\.pi\s*\*\s*eta",  # mu^RR, mu^RT overlap form, in-plane drift inside 2b
    r"\b2\s*\*\s*b\s*(\*\s*b|\*\*\s*2)\s*/\s*\(?\s*3",  # RPY far field 2 b^2/(3 r^3)
    r"\b2\s*\*\s*b\s*(\*\s*b|\*\*\s*2)\s*/\s*r\w*\s*\*\*\s*4",  # in-plane drift 2 b^2/r^4
    r"\b9\s*\*\s*r\w*\s*/\s*\(?\s*32",  # overlap form 1 - 9 r/(32 b)
    r"\b35(\.0)?\s*/\s*24",  # 3s pressure (35/24) eta b^3
    r"\b5(\.0)?\s*\*\s*eta\s*\*\s*b",  # 2s pressure 5 eta b^2
    r"\b4(\.0)?\s*/\s*3(\.0)?\)?\s*\*\s*b\s*\*\*\s*4",  # 2s propulsion (4/3) b^4 grad phi
    r"\b60\s*\*\s*r\w*\s*\*\*\s*7",  # 4a propulsion b^4/(60 r^7)
)


def _code_lines(path: pathlib.Path):
    """(line number, code) of a module with strings and comments blanked (docstrings may quote formulas)."""
    text = path.read_text()
    lines = text.splitlines()
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type in (tokenize.STRING, tokenize.COMMENT):
            (r0, c0), (r1, c1) = tok.start, tok.end
            for r in range(r0, r1 + 1):
                lo = c0 if r == r0 else 0
                hi = c1 if r == r1 else len(lines[r - 1])
                lines[r - 1] = lines[r - 1][:lo] + " " * (hi - lo) + lines[r - 1][hi:]
    return enumerate(lines, 1)


def _formula_copies(root: pathlib.Path) -> list[str]:
    hits = []
    for package in ("particles", "closures", "smolu"):
        for path in sorted((root / package).rglob("*.py")):
            rel = path.relative_to(root).as_posix()
            if any(rel == g or (g.endswith("/") and rel.startswith(g)) for g in GEOMETRY_MODULES):
                continue
            for no, line in _code_lines(path):
                if any(re.search(p, line) for p in MOBILITY_SIGNATURES):
                    hits.append(f"{rel}:{no}: {line.strip()}")
    return hits


def test_mobility_formulas_only_in_the_geometry_modules():
    """Every integrator, closure and model takes its hydrodynamics from the geometry object (``geometry.kernels``,
    ``geometry.greens``, ``geometry.inplane(...)``); a retyped formula is a second source that can drift.
    ``SMOLU_LAYOUT_ROOT`` points the scan at another tree (the original one, to see that it fails there)."""
    root = pathlib.Path(os.environ.get("SMOLU_LAYOUT_ROOT", ROOT))
    hits = _formula_copies(root)
    assert not hits, "hydrodynamic formulas outside the geometry modules:\n" + "\n".join(hits)


def test_formula_scan_sees_a_copy(tmp_path):
    """The scan finds a retyped RPY coefficient in code (and not in a docstring): the test above can fail."""
    (tmp_path / "particles").mkdir()
    (tmp_path / "particles" / "copy.py").write_text(
        '"""mu_T = 1/(6 * np.pi * eta * b)"""\n\ndef f(b, eta):\n    return 1 / (6 * np.pi * eta * b)\n')
    assert _formula_copies(tmp_path) == ["particles/copy.py:4: return 1 / (6 * np.pi * eta * b)"]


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


@pytest.mark.slow
def test_trap_lattice_example_shows_the_mirror_symmetric_rotation(tmp_path):
    script = ROOT / "examples" / "trap_lattice_3x3.py"
    out = subprocess.run([sys.executable, str(script), "--out", str(tmp_path), "--t-end", "40"], capture_output=True,
                         text=True, timeout=600, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "trap_lattice_3x3.png").stat().st_size > 10_000
    lines = (tmp_path / "trap_lattice_3x3.txt").read_text().splitlines()
    axis = float([s for s in lines if s.startswith("symmetry axis")][0].split("= ")[1])
    mirror = [s for s in lines if s.startswith("mirror pairs")][0]
    pair, off = (float(mirror.split(k)[1].split(",")[0]) for k in ("down)| = ", "off the axis = "))
    assert axis < 1e-12 and pair < 1e-10 and off > 1e-2


def test_linear_trap_lattice_example_finds_stable_rest_states(tmp_path):
    script = ROOT / "examples" / "trap_lattice_line.py"
    out = subprocess.run([sys.executable, str(script), "--out", str(tmp_path), "--draws", "1", "--t-end", "1500"],
                         capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "trap_lattice_line.png").stat().st_size > 10_000
    lines = (tmp_path / "trap_lattice_line.txt").read_text().splitlines()
    along = [s for s in lines if "p along the line" in s and not s.startswith("N = 1,")]
    assert len(along) == 5 and all("(stable)" in s for s in along)
    for s in along:                                   # every rest radius below R*: the neighbours push back
        radii = [float(x) for x in s.split("radii/R* = ")[1].split(";")[0].split(", ")]
        assert max(radii) < 0.9 and float(s.split("residual ")[1].split(",")[0]) < 1e-11
    away = [s for s in lines if "pointing away" in s]
    assert len(away) == 3 and all("(unstable)" in s for s in away)
    assert "(along the line)" in [s for s in lines if s.strip().startswith("draw 0")][0]


@pytest.mark.slow
def test_triangle_of_traps_example_finds_the_limit_cycle(tmp_path):
    """The triangle's limit cycle: the pair turns once round in opposite senses per period, the apex not at all; the
    orbit returns to itself and is the mirror image of itself half a period later; the dissipation dips below and
    rises above three isolated colloids', the order-4 values converged, the superposition within 1 %."""
    script = ROOT / "examples" / "trap_lattice_triangle.py"
    out = subprocess.run([sys.executable, str(script), "--out", str(tmp_path), "--quick"], capture_output=True,
                         text=True, timeout=900, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "trap_lattice_triangle.png").stat().st_size > 10_000
    lines = (tmp_path / "trap_lattice_triangle.txt").read_text().splitlines()
    ret = [s for s in lines if s.startswith("limit cycle")][0]
    assert float(ret.split("of the orbit size")[0].split(", ")[-1]) < 1e-8
    turns = [s for s in lines if s.startswith("turns per period")][0]
    apex, up, down = (float(turns.split(k)[1].split(",")[0].split(";")[0]) for k in ("apex ", "up ", "down "))
    assert abs(apex) < 1e-3 and abs(up + 1) < 1e-3 and abs(down - 1) < 1e-3
    sym = [s for s in lines if s.startswith("mirror symmetry")][0]
    assert float(sym.split("half-period shift ")[1].split()[0]) < 1e-6
    e = [s for s in lines if s.startswith("E/(3 E0) over a period")][0]
    lo, hi = float(e.split("min ")[1].split()[0]), float(e.split("max ")[1].split()[0])
    assert lo < 0.95 and hi > 1.05 and float(e.split("largest difference ")[1]) < 0.01
    for s in [s for s in lines if "vs order" in s]:
        vals = dict(kv.split(": ") for kv in s.split("vs order: ")[1].split(", "))
        assert abs(float(vals["4"]) - float(vals["8"])) < 1e-6
    assert float([s for s in lines if s.startswith("corr(E")][0].split("= ")[1]) < -0.5


@pytest.mark.slow
def test_noisy_trap_lattice_example_loses_the_synchronisation(tmp_path):
    """kT = 0 and 1e-10: mirror synchronisation S = 1, the front corners turning at opposite rates; by kT = 0.03
    (Pe = 140) the noise has destroyed it (S within 3 SE of 0.3 or below)."""
    script = ROOT / "examples" / "trap_lattice_noise.py"
    out = subprocess.run([sys.executable, str(script), "--out", str(tmp_path), "--realizations", "8", "--t-end",
                          "200"], capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "trap_lattice_noise.png").stat().st_size > 10_000
    rows = {}
    for s in (tmp_path / "trap_lattice_noise.txt").read_text().splitlines():
        if s.strip().startswith("kT = "):
            kT = float(s.split("kT = ")[1].split()[0])
            S, se = (float(x) for x in s.split("S = ")[1].split(";")[0].split(" +- "))
            rates = [float(x.split(" +- ")[0]) for x in s.split("rates ")[1].split(" (")[0].split(", ")]
            rows[kT] = (S, se, rates)
    for kT in (0.0, 1e-10):
        S, se, (up, down) = rows[kT]
        assert S > 1 - 1e-9 and up < -0.01 and abs(up + down) < 1e-6
    S, se, _ = rows[0.03]
    assert S - 3 * se < 0.3


@pytest.mark.slow
def test_mips_example_finds_coexistence_around_the_critical_density(tmp_path):
    """N = 4000 at Pe = 100 (F_a sigma/eps = 24): v(phi) linear (Bialke, Loewen, Speck 2013: largest residual of the
    fit below 1 % of v0); the slab coexists with a gas below and a dense phase above the critical packing fraction
    0.597(3) of Siebert et al. (PRE 98, 030601 (2018), Pe_c = 40(2) < 100), 0.3 apart at least; a homogeneous fluid
    at phi = 0.7 (inside the continuum's spinodal) separates within t = 12 and one at 0.3 (in the gas) does not."""
    import json

    script = ROOT / "examples" / "mips_abp2d.py"
    out = subprocess.run([sys.executable, str(script), "--out", str(tmp_path), "--n", "4000", "--pe", "100",
                          "--t-slab", "30", "--t-modes", "12"], capture_output=True, text=True, timeout=1200, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "mips_abp2d.png").stat().st_size > 10_000
    res = json.loads((tmp_path / "mips_abp2d.json").read_text())
    assert res["phi_star_worst_residual"] < 0.01
    slab = res["slabs"][0]
    assert slab["phi_gas"] + 3 * slab["se_gas"] < 0.597 < slab["phi_dense"] - 3 * slab["se_dense"]
    assert slab["phi_dense"] - slab["phi_gas"] > 0.3
    lo, hi = res["spinodal_continuum"]
    modes = {m["phi"]: m for m in res["modes"]}
    assert lo < 0.7 < hi and modes[0.7]["separates"] and not modes[0.3]["separates"]


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow  # (moved to the slow checks to keep the default run under 15 min)
def test_linear_system_convergence_example_reaches_the_exact_results(tmp_path):
    script = ROOT / "examples" / "linear_system_convergence.py"
    out = subprocess.run([sys.executable, str(script), "--out", str(tmp_path), "--max-order", "8"],
                         capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "linear_system_convergence.png").stat().st_size > 10_000
    lines = (tmp_path / "linear_system_convergence.txt").read_text().splitlines()
    worst = float([s for s in lines if s.startswith("mobility functions r/b = 3, order 8")][0].split()[-1])
    wall = float([s for s in lines if s.startswith("Brenner wall h/b = 3")][0].split("8: ")[1])
    lub = [s for s in lines if s.startswith("r/b = 2.05")][0]
    with_lub, without = (float(lub.split(k)[1].split(",")[0]) for k in ("correction ", "without "))
    assert worst < 1e-5 and wall < 1e-11 and with_lub < 1e-12 and without > 0.1
