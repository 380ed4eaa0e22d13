"""Continuum fields in VTK (``meshio``), for ParaView and OVITO: the orientational moments of a model's state
(:meth:`smolu.models.base.Model.order_fields`: density, polarisation, ...) as cell data on the spatial grid.

:func:`write_vtk` writes one ``.vtu`` file (an unstructured grid of the Cartesian cells: lines in 1D, quads in 2D at
z = 0, hexahedra in 3D); :func:`write_vtk_series` one file per frame and a ParaView collection (``.pvd``) with the
frame times. Scalars are cell arrays of shape (cells,), vectors (cells, 3) (padded with zeros in 1D and 2D),
tensors (cells, 9) (row-major). ``meshio.read`` reads the files back.
"""

from __future__ import annotations

import pathlib

import numpy as np

__all__ = ["write_vtk", "write_vtk_series", "grid_mesh"]


def grid_mesh(grid):
    """``(points (P, 3), cell type, connectivity (C, k))`` of the cells of a Cartesian py-pde ``grid`` (1-3 axes), the
    cells in C order of the grid's data (the last axis fastest)."""
    dim = grid.num_axes
    if dim not in (1, 2, 3):
        raise ValueError(f"VTK export needs a grid of 1-3 axes, got {dim}")
    edges = [np.linspace(lo, hi, n + 1) for (lo, hi), n in zip(grid.axes_bounds, grid.shape)]
    npts = [len(e) for e in edges]
    mesh = np.meshgrid(*edges, indexing="ij")
    points = np.zeros((int(np.prod(npts)), 3))
    for a in range(dim):
        points[:, a] = mesh[a].ravel()
    idx = np.arange(points.shape[0]).reshape(npts)
    n = grid.shape
    if dim == 1:
        i = np.arange(n[0])
        return points, "line", np.stack([idx[i], idx[i + 1]], -1)
    if dim == 2:
        i, j = (a.ravel() for a in np.meshgrid(np.arange(n[0]), np.arange(n[1]), indexing="ij"))
        return points, "quad", np.stack([idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]], -1)
    i, j, k = (a.ravel() for a in np.meshgrid(*(np.arange(m) for m in n), indexing="ij"))
    corners = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
    return points, "hexahedron", np.stack([idx[i + a, j + b, k + c] for a, b, c in corners], -1)


def _cell_arrays(fields: dict, grid) -> dict:
    ncell = int(np.prod(grid.shape))
    out = {}
    for name, f in fields.items():
        data = np.asarray(f.data, float)
        rank = data.ndim - grid.num_axes
        if rank == 0:
            out[name] = data.ravel()
        elif rank == 1:
            v = np.zeros((ncell, 3))
            v[:, :data.shape[0]] = data.reshape(data.shape[0], -1).T
            out[name] = v
        elif rank == 2:
            t = np.zeros((ncell, 3, 3))
            d = data.shape[0]
            t[:, :d, :d] = np.moveaxis(data.reshape(d, d, -1), -1, 0)
            out[name] = t.reshape(ncell, 9)
        else:
            raise ValueError(f"field {name!r} has rank {rank}; VTK export takes scalars, vectors and rank-2 tensors")
    return out


def write_vtk(path, model, state) -> pathlib.Path:
    """Write the order fields of ``state`` (``model.order_fields(state)``: fields on one spatial grid) to ``path``
    (.vtu)."""
    import meshio

    fields = model.order_fields(state)
    grids = {id(f.grid) for f in fields.values()}
    grid = next(iter(fields.values())).grid
    if len(grids) > 1 and any(f.grid.shape != grid.shape for f in fields.values()):
        raise ValueError("the order fields of this model live on different grids; export them one by one")
    points, kind, cells = grid_mesh(grid)
    data = _cell_arrays(fields, grid)
    path = pathlib.Path(path)
    meshio.write(str(path), meshio.Mesh(points, [(kind, cells)], cell_data={k: [v] for k, v in data.items()}),
                 file_format="vtu")
    return path


def write_vtk_series(folder, model, times, states, *, name: str = "fields") -> pathlib.Path:
    """One ``<name>_<i>.vtu`` per frame in ``folder`` and ``<name>.pvd``, the ParaView collection with the times;
    returns the .pvd path."""
    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    entries = []
    for i, (t, s) in enumerate(zip(times, states)):
        p = write_vtk(folder / f"{name}_{i:04d}.vtu", model, s)
        entries.append(f'    <DataSet timestep="{float(t)!r}" part="0" file="{p.name}"/>')
    pvd = folder / f"{name}.pvd"
    pvd.write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
                   + "\n".join(entries) + "\n  </Collection>\n</VTKFile>\n")
    return pvd
