"""Progress bars: silent in logs and pipes and when quiet; tqdm.auto on a terminal and inside Jupyter."""

import sys

from smolu.app import progress


def test_silent_without_a_terminal_and_when_quiet(monkeypatch):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False, raising=False)
    monkeypatch.setattr(progress, "in_notebook", lambda: False)
    bar = progress.progress_bar(10, desc="x", initial=3)
    assert isinstance(bar, progress._Silent) and bar.n == 3
    bar.update(2)
    assert bar.n == 5
    assert isinstance(progress.progress_bar(10, desc="x", quiet=True), progress._Silent)


def test_a_notebook_gets_a_tqdm_auto_bar(monkeypatch):
    from tqdm.auto import tqdm

    monkeypatch.setattr(sys.stderr, "isatty", lambda: False, raising=False)
    monkeypatch.setattr(progress, "in_notebook", lambda: True)
    bar = progress.progress_bar(10, desc="x", initial=4)
    try:
        assert isinstance(bar, tqdm) and bar.n == 4 and bar.total == 10
    finally:
        bar.close()


def test_not_a_notebook_outside_ipython():
    assert progress.in_notebook() is False  # plain pytest: no ZMQ kernel shell
