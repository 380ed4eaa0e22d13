"""Progress bars (tqdm) for long runs: shown only when stderr is a terminal and not ``quiet``."""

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


def progress_bar(total: int, *, desc: str, initial: int = 0, quiet: bool = False, unit: str = "step"):
    """A tqdm bar over ``total`` units starting at ``initial`` (a resumed run), or a silent stand-in when
    ``quiet`` or when stderr is not a terminal (logs, CI, pipes)."""
    if quiet or not sys.stderr.isatty():
        return _Silent(total=total, initial=initial)
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=desc, unit=unit, leave=False, dynamic_ncols=True)
