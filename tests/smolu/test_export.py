"""VTK of a model's order fields read back with meshio (the writer's own reader): the cell values equal the fields."""

import meshio
import numpy as np

import particles
from particles import fields as F
from smolu.export import grid_mesh, write_vtk, write_vtk_series
from smolu.models.abp2d import ABP2D, make_grid

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))


def test_vtk_cells_hold_the_order_fields(tmp_path):
    grid = make_grid((-4, 4), (-3, 3), (8, 6, 8))
    model = ABP2D(FLUID, kT=1.0, v0=2.0, fields=F.HarmonicTraps(0.75), scheme="central")
    state = model.steady_state(grid)
    of = model.order_fields(state)
    mesh = meshio.read(write_vtk(tmp_path / "c.vtu", model, state))
    np.testing.assert_array_equal(mesh.cell_data["density"][0], of["density"].data.ravel())
    pol = mesh.cell_data["polarisation"][0]
    np.testing.assert_array_equal(pol[:, 0], of["polarisation"].data[0].ravel())
    np.testing.assert_array_equal(pol[:, 2], 0.0)
    # each quad's centre is the cell centre of the field at the same index
    centres = mesh.points[mesh.cells[0].data].mean(axis=1)
    x, y = np.meshgrid(*of["density"].grid.axes_coords, indexing="ij")
    np.testing.assert_allclose(centres[:, 0], x.ravel(), atol=1e-12)
    np.testing.assert_allclose(centres[:, 1], y.ravel(), atol=1e-12)


def test_hexahedra_and_series(tmp_path):
    import pde

    g = pde.CartesianGrid([(0, 1), (0, 2), (0, 3)], [2, 3, 4])
    points, kind, cells = grid_mesh(g)
    assert kind == "hexahedron" and cells.shape == (24, 8) and points.shape == (60, 3)
    np.testing.assert_allclose(points[cells].mean(axis=1), np.stack(
        [a.ravel() for a in np.meshgrid(*g.axes_coords, indexing="ij")], -1), atol=1e-12)
    grid = make_grid((-4, 4), (-4, 4), (6, 6, 8))
    model = ABP2D(FLUID, kT=1.0, v0=0.0, fields=F.HarmonicTraps(1.0))
    s0 = model.initial_state(grid, "gaussian", width=1.0)
    pvd = write_vtk_series(tmp_path / "vtk", model, [0.0, 0.5], [s0, s0])
    text = pvd.read_text()
    assert 'timestep="0.5"' in text and "fields_0001.vtu" in text
    assert meshio.read(tmp_path / "vtk" / "fields_0001.vtu").cell_data["density"][0].shape == (36,)
