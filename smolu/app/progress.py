"""Progress bars (``tqdm.auto``: text on a terminal, a widget in Jupyter) for long runs: shown when stderr is a
terminal or the code runs in a Jupyter kernel, and not ``quiet``."""

from __future__ import annotations

import sys

__all__ = ["progress_bar"]


class _Silent:
    """Stand-in with tqdm's ``update``/``close``/``set_postfix_str`` that prints nothing."""

    def __init__(self, total=None, initial=0, **_):
        self.total, self.n = total, initial

    def update(self, n=1):
        self.n += n

    def set_postfix_str(self, *_a, **_k):
        pass

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def in_notebook() -> bool:
    """True inside a Jupyter (IPython kernel) session."""
    ipy = sys.modules.get("IPython")
    shell = ipy.get_ipython() if ipy is not None and hasattr(ipy, "get_ipython") else None
    return shell is not None and type(shell).__name__ == "ZMQInteractiveShell"


def progress_bar(total: int, *, desc: str, initial: int = 0, quiet: bool = False, unit: str = "step"):
    """A ``tqdm.auto`` bar over ``total`` units starting at ``initial`` (a resumed run), or a silent stand-in when
    ``quiet`` or when neither stderr is a terminal nor the code runs in Jupyter (logs, CI, pipes)."""
    if quiet or not (sys.stderr.isatty() or in_notebook()):
        return _Silent(total=total, initial=initial)
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=initial, desc=desc, unit=unit, leave=False, dynamic_ncols=True)
