"""Shared IO of a results folder: atomic writes, the field file, the study a folder holds, the version.

Used by :mod:`smolu.app.results` (which writes folders) and :mod:`smolu.app.plots` (which reads them); neither
imports the other.
"""

from __future__ import annotations

import contextlib
import json
import os
import pathlib

import numpy as np

__all__ = ["atomic_path", "read_fields", "read_study", "package_version"]


def package_version() -> str:
    """Installed version of the ``smolu`` distribution ("unknown" when run from a bare checkout)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("smolu")
    except PackageNotFoundError:  # pragma: no cover - the package is installed in every supported setup
        return "unknown"


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; on success ``os.replace`` it onto ``path`` (atomic on POSIX),
    on failure remove it. Readers see the old file or the new one, never a partial one."""
    path = pathlib.Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def read_fields(path):
    """``(times (T,), fields [ScalarField or FieldCollection], info)`` of a fields.h5 written by
    :meth:`smolu.app.results.ResultsFolder.write_fields`."""
    import pde

    storage = pde.FileStorage(path, write_mode="readonly")
    try:
        times = np.asarray(storage.times[()])
        fields = [storage[i] for i in range(len(storage))]
        info = dict(storage.info)
    finally:
        storage.close()
    return times, fields, info


def read_study(folder):
    """The validated study (:class:`smolu.app.study.Study`, without its text) that a results folder holds
    (its study.json); FileNotFoundError if the folder has none."""
    from .study import Study

    folder = pathlib.Path(folder)
    p = folder / "study.json"
    if not p.exists():
        raise FileNotFoundError(f"{folder} is not a results folder (no study.json)")
    return Study(json.loads(p.read_text())["study"])
