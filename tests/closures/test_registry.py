"""Closures by name."""

import numpy as np
import pytest

from closures import registry


def test_names_and_unknown():
    assert registry.names() == ["effective_speed", "excluded_volume", "ideal", "mean_field", "tabulated", "wca"]
    with pytest.raises(ValueError, match=r"unknown closure 'kirkwood'; valid: \['effective_speed'"):
        registry.get("kirkwood")


def test_pair_functions():
    r = np.array([0.0, 1.5, 2.0, 3.0])
    assert np.array_equal(registry.get("mean_field").g(r, 1.0), np.ones(4))
    assert np.array_equal(registry.get("excluded_volume").g(r, 1.0), [0, 0, 1, 1])
    assert not registry.get("ideal").hydrodynamic
    tab = registry.get("tabulated", r=[0.0, 2.0, 2.5], g=[0.0, 2.0, 1.2])
    assert np.allclose(tab.g(np.array([1.0, 2.25, 10.0]), 1.0), [1.0, 1.6, 1.0])
    es = registry.get("effective_speed", rho_star=2.0)
    assert np.allclose(es.speed_factor(np.array([0.0, 1.0, 3.0])), [1.0, 0.5, 0.0])


def test_tabulated_from_files(tmp_path):
    import h5py

    r, g = np.linspace(0, 4, 9), np.linspace(0, 1, 9)
    np.savetxt(tmp_path / "g.txt", np.stack([r, g], 1))
    with h5py.File(tmp_path / "g.h5", "w") as f:
        f["r"], f["g"] = r, g
    for name in ("g.txt", "g.h5"):
        t = registry.Tabulated.from_file(tmp_path / name)
        assert np.allclose(t.g(np.array([1.0, 3.0]), 1.0), [0.25, 0.75])


def test_bad_input():
    with pytest.raises(ValueError, match="equal length"):
        registry.get("tabulated", r=[0.0, 1.0], g=[1.0])
    with pytest.raises(ValueError, match="increasing"):
        registry.get("tabulated", r=[1.0, 0.5], g=[1.0, 1.0])
    with pytest.raises(ValueError, match="rho_star"):
        registry.get("effective_speed", rho_star=-1.0)


def test_closed_system_pair_factor():
    assert registry.get("mean_field").pair_factor == 1.0
    assert registry.get("mean_field", n_particles=10).pair_factor == 0.9
    assert registry.get("excluded_volume", n_particles=4).pair_factor == 0.75
    assert registry.get("tabulated", r=[0, 1], g=[1, 1], n_particles=2).pair_factor == 0.5
    with pytest.raises(ValueError, match="n_particles"):
        registry.get("mean_field", n_particles=1)


def test_wca_closure():
    w = registry.get("wca", epsilon_kT=2.0)
    r = np.array([1.5, 2.0 - 1e-9, 2.0, 3.0])
    g = w.g(r, 1.0)
    assert g[0] < 1e-10 and abs(g[1] - 1) < 1e-6 and g[2] == 1.0 and g[3] == 1.0  # repulsion ends at contact
    # g = exp(-U/kT) at one point by hand: r = 1.9, sigma = 2/2^(1/6)
    s = 2 / 2 ** (1 / 6)
    u = 4 * 2.0 * ((s / 1.9) ** 12 - (s / 1.9) ** 6) + 2.0
    assert np.isclose(w.g(np.array([1.9]), 1.0)[0], np.exp(-u), rtol=1e-12)
    assert np.array_equal(registry.get("wca", epsilon_kT=0.0).g(r, 1.0), np.ones(4))
    with pytest.raises(ValueError, match="epsilon_kT"):
        registry.get("wca", epsilon_kT=-1.0)
