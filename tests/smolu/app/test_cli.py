"""The ``smolu`` command: exit codes and one-line errors, every example study runs (``--quick``), a run
killed with SIGKILL resumes to the same bits, and the console entry point works in a subprocess."""

import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from smolu.app import results as R
from smolu.app.cli import main

ROOT = pathlib.Path(__file__).parents[3]
STUDIES = sorted((ROOT / "examples" / "studies").glob("*.toml"))

KILL = """
[study]
model = "abp2d"
[physics]
kT = 1.0
v0 = 2.0
[physics.trap]
stiffness = 0.75
[numerics]
solver = "euler"
scheme = "upwind"
t_end = 5.0
checkpoint_every = 20
[numerics.grid]
x = [-6.0, 6.0]
y = [-6.0, 6.0]
shape = [16, 16, 8]
[output]
frames = 4
figures = false
"""


def test_help_and_usage(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for cmd in ("run", "ensemble", "compare", "closure-test", "plot", "check", "schema"):
        assert cmd in out
    assert "smolu compare examples/studies/flagship_abp_trap.toml" in out
    assert main(["ensemble", "--help"]) == 0
    assert "--scheduler ADDRESS" in capsys.readouterr().out
    assert main([]) == 2  # no subcommand: usage error
    assert main(["schema"]) == 0
    assert "physics.trap" in capsys.readouterr().out


def test_bad_study_is_one_line_naming_the_key(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(KILL.replace("kT = 1.0", "kT = -1.0"))
    assert main(["run", str(bad), "--out", str(tmp_path / "r")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "physics.kT = -1.0 is out of range: allowed 0 < kT" in err
    assert not (tmp_path / "r").exists()  # validated before anything is written
    assert main(["check", str(tmp_path / "missing.toml")]) == 1
    assert "does not exist" in capsys.readouterr().err
    assert main(["run", str(bad), "--set", "physics.kT=1.0", "--set", "numerics.dt=100", "--out",
                 str(tmp_path / "r")]) == 1
    assert "numerics.dt = 100 exceeds the explicit stability bound" in capsys.readouterr().err
    assert main(["run", str(bad), "--set", "physics.kT", "--out", str(tmp_path / "r")]) == 1
    assert "--set needs KEY=VALUE" in capsys.readouterr().err
    assert main(["run", str(bad), "--resume", "--set", "physics.kT=1", "--out", str(tmp_path / "none")]) == 1
    assert "holds no earlier run" in capsys.readouterr().err


def test_closure_test(tmp_path, capsys):
    """closure-test runs the study's hydrodynamic ensemble and reports every closure; a study without a trap
    gets exit code 2 and a one-line reason."""
    code = main(["closure-test", str(ROOT / "examples" / "studies" / "flagship_abp_trap.toml"), "--quick", "-q",
                 "--out", str(tmp_path / "ct")])
    assert code == 0
    text = (tmp_path / "ct" / "summary.txt").read_text()
    assert "closure test" in text and "mean_field: chi2/dof" in text and "tabulated: chi2/dof" in text
    assert (tmp_path / "ct" / "hydro.h5").exists() and (tmp_path / "ct" / "hydro.png").exists()
    capsys.readouterr()
    code = main(["closure-test", str(ROOT / "examples" / "studies" / "abp2d_sedimentation.toml"), "--quick", "-q",
                 "--out", str(tmp_path / "ct2")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "needs model abp2d with a trap" in err[0]


def test_distributed_option_without_the_module_is_a_clear_error(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "particles.brownian.distributed", None)  # import fails
    code = main(["ensemble", str(ROOT / "examples" / "studies" / "flagship_abp_trap.toml"), "--quick",
                 "--workers", "2", "--out", str(tmp_path), "-q"])
    assert code == 2
    assert "distributed ensembles need particles.brownian.distributed" in capsys.readouterr().err
    assert main(["ensemble", str(ROOT / "examples" / "studies" / "flagship_abp_trap.toml"), "--quick",
                 "--workers", "0", "--out", str(tmp_path), "-q"]) == 1


@pytest.mark.parametrize("path", STUDIES, ids=lambda p: p.stem)
def test_every_example_study_runs_quick(path, tmp_path, capsys):
    """``smolu run STUDY --quick`` (and ``compare`` where the study has an ensemble) exits 0 and writes the
    results folder: fields.h5, summary.txt, figures."""
    from smolu.app.study import load_study

    st = load_study(path, quick=True)
    cmd = "compare" if st["ensemble"] is not None and st.model != "trap3d" else "run"
    assert main([cmd, str(path), "--quick", "--out", str(tmp_path), "-q"]) == 0
    out = capsys.readouterr().out
    assert f"study {st.name} (model {st.model})" in out
    names = {p.name for p in tmp_path.iterdir()}
    assert {"fields.h5", "summary.txt", "summary.json", "study.toml", "continuum.png"} <= names
    assert (tmp_path / "study.toml").read_text() == path.read_text()
    for png in tmp_path.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    if cmd == "compare":
        assert {"ensemble.h5", "compare.h5", "compare.png", "ensemble_moments.png"} <= names
        assert "[compare]" in out
    if st.model == "trap3d":
        assert main(["ensemble", str(path), "--quick", "--out", str(tmp_path), "-q"]) == 0
        assert "exact: <r^2> = 5.3333" in (tmp_path / "summary.txt").read_text()


def test_a_model_whose_state_is_a_field_collection_evolves_through_the_cli(tmp_path, capsys):
    """polar2d's state is (rho, m), a FieldCollection: the euler evolution, its frames and the moment figure."""
    path = ROOT / "examples" / "studies" / "polar2d_trap.toml"
    assert main(["run", str(path), "--quick", "--out", str(tmp_path), "-q", "--set", "numerics.solver=euler",
                 "--set", "numerics.t_end=0.2"]) == 0
    assert (tmp_path / "continuum_moments.png").exists()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["continuum"]["values"]["t_end"] == pytest.approx(0.2)
    assert summary["continuum"]["values"]["mass"] == pytest.approx(1.0, rel=1e-12)
    capsys.readouterr()


def test_plot_redraws_the_figures_from_the_files(tmp_path, capsys):
    study = ROOT / "examples" / "studies" / "flagship_abp_trap.toml"
    assert main(["compare", str(study), "--quick", "--out", str(tmp_path), "-q", "--no-figures"]) == 0
    assert not list(tmp_path.glob("*.png"))
    assert main(["plot", str(tmp_path)]) == 0
    drawn = {p.name for p in tmp_path.glob("*.png")}
    assert {"continuum.png", "ensemble_moments.png", "ensemble_density.png", "compare.png"} <= drawn
    assert main(["plot", str(tmp_path / "nothing")]) == 1
    assert "does not exist" in capsys.readouterr().err


def test_sigkill_mid_run_then_resume_gives_the_same_bits(tmp_path):
    """Kill a time evolution with SIGKILL after its first checkpoint, run the same command again: the
    final fields equal those of an uninterrupted run bit for bit, and the subprocess entry point works."""
    study = tmp_path / "kill.toml"
    study.write_text(KILL)
    cut = tmp_path / "cut"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "smolu.app.cli", "run", str(study), "--out", str(cut), "-q"],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ckpt = cut / "continuum.ckpt.h5"
    deadline = time.monotonic() + 300  # a loaded machine compiles slowly (numba cache helps)
    while not ckpt.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    with h5py.File(ckpt) as f:  # the checkpoint is complete (atomic) and the run was cut mid-way
        step = int(f.attrs["step"])
    from smolu.app.study import build_equation, build_grid, load_study, time_grid

    st = load_study(study)
    total = time_grid(st, build_equation(st), build_grid(st))["total"]
    assert 0 < step < total
    assert not (cut / "fields.h5").exists()
    # (the upwind 16 x 16 x 8 grid is chosen for speed and fails the trust checks: accepted here)
    assert main(["run", str(study), "--out", str(cut), "-q", "--resume", "--keep-checkpoints",
                 "--accept-untrusted"]) == 0
    assert (cut / "continuum.ckpt.h5").exists()  # kept on request
    assert main(["run", str(study), "--out", str(tmp_path / "full"), "-q", "--accept-untrusted"]) == 0
    assert not (tmp_path / "full" / "continuum.ckpt.h5").exists()  # removed after the successful run
    a, b = R.read_fields(cut / "fields.h5"), R.read_fields(tmp_path / "full" / "fields.h5")
    np.testing.assert_array_equal(a[0], b[0])
    for fa, fb in zip(a[1], b[1]):
        np.testing.assert_array_equal(fa.data, fb.data)
    assert json.loads((cut / "summary.json").read_text())["continuum"]["values"]["r2"] == \
        json.loads((tmp_path / "full" / "summary.json").read_text())["continuum"]["values"]["r2"]
    # a subprocess run of the entry point that is left alone exits 0 and prints the summary
    done = subprocess.run([sys.executable, "-m", "smolu.app.cli", "run", str(study), "--out", str(cut), "-q"], env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 3 and "euler evolution to t = 5" in done.stdout  # untrusted: exit 3, results written
    assert "smolu: untrusted: continuum: exact_r2" in done.stderr


def test_export_writes_gsd_xyz_and_vtk_that_read_back(tmp_path, capsys):
    """``smolu export FOLDER``: the ensemble's final particles as GSD and extended XYZ (one frame of all M
    realizations of one particle, a 2D box), the fields as VTK with a ParaView collection; values equal."""
    import gsd.hoomd
    import meshio

    from particles.brownian import estimators
    from particles.brownian.export import read_xyz

    study = tmp_path / "small.toml"
    study.write_text(KILL.replace('solver = "euler"', 'solver = "steady"').replace("t_end = 5.0\n", "")
                     + "[ensemble]\nrealizations = 50\nsteps = 10\ndt = 2e-3\n")
    out = tmp_path / "out"
    assert main(["compare", str(study), "--out", str(out), "-q", "--accept-untrusted"]) == 0
    capsys.readouterr()
    assert main(["export", str(out)]) == 0
    printed = capsys.readouterr().out.split()
    assert {pathlib.Path(p).name for p in printed} == {"ensemble.gsd", "ensemble.xyz", "fields.pvd"}
    final = estimators.load(out / "ensemble.h5", "final")[0]
    with gsd.hoomd.open(str(out / "ensemble.gsd"), mode="r") as f:
        frame = f[0]
        assert len(f) == 1 and frame.particles.N == 50 and frame.configuration.dimensions == 2
        np.testing.assert_array_equal(frame.particles.position, final["positions"][:, 0].astype(np.float32))
    pos, ori, _ = read_xyz(out / "ensemble.xyz")
    np.testing.assert_array_equal(pos[0], final["positions"][:, 0])
    rho = R.read_fields(out / "fields.h5")[1][0].data.sum(axis=2) * (2 * np.pi / 8)
    np.testing.assert_allclose(meshio.read(out / "vtk" / "fields_0000.vtu").cell_data["density"][0], rho.ravel(),
                               rtol=1e-12)
    assert main(["export", str(tmp_path / "none")]) == 1


def test_workers_warns_when_the_work_is_too_small(tmp_path, capsys, monkeypatch):
    """--workers on an ideal ensemble of 4000 x 1000 particle-steps (well below SMALL_WORK) says it will not pay;
    the warning is on stderr before anything runs (the distributed module is absent here: exit 2)."""
    monkeypatch.setitem(sys.modules, "particles.brownian.distributed", None)
    code = main(["ensemble", str(ROOT / "examples" / "studies" / "flagship_abp_trap.toml"), "--quick",
                 "--workers", "2", "--out", str(tmp_path), "-q"])
    err = capsys.readouterr().err
    assert code == 2 and "too little work to pay for starting 2 Dask workers" in err


def test_a_results_folder_that_is_a_file_is_refused_by_name(tmp_path, capsys):
    (tmp_path / "out").write_text("not a folder")
    study = tmp_path / "s.toml"
    study.write_text(KILL)
    assert main(["run", str(study), "--out", str(tmp_path / "out"), "-q"]) == 1
    assert "is a file, not a folder" in capsys.readouterr().err
    assert (tmp_path / "out").read_text() == "not a folder"  # nothing lost


def test_closure_test_of_the_confined_dipoles(tmp_path, capsys):
    """closure-test of model dipoles3d: N dipoles with RPY and 2s flows against the mean field and the particles' own
    g (a few realizations: the command and its files, not the physics, which tests/smolu/compare/test_dipoles.py
    checks); a dipoles study on a wall is refused by name."""
    path = ROOT / "examples" / "studies" / "dipoles3d_confined.toml"
    small = ["--set", "closure.n_particles=4", "--set", "closure.realizations=4", "--set", "closure.steps=20",
             "--set", "closure.sample_every=10", "--set", "closure.samples=2", "--set", "closure.dt=0.01"]
    assert main(["closure-test", str(path), "--quick", "-q", "--out", str(tmp_path / "d"), *small]) == 0
    text = (tmp_path / "d" / "summary.txt").read_text()
    assert "closure test: N = 4 dipoles" in text and "tabulated_oriented" in text
    assert (tmp_path / "d" / "hydro.png").exists()
    capsys.readouterr()
    wall = ROOT / "examples" / "studies" / "dipoles3d_wall.toml"
    assert main(["closure-test", str(wall), "--quick", "-q", "--out", str(tmp_path / "w"), *small]) == 2
    assert "needs physics.geometry = \"unbounded\"" in capsys.readouterr().err
