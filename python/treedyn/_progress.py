"""Progress bars (tqdm) of the long runs: :func:`treedyn.simulate`, :func:`treedyn.rollout`,
:func:`treedyn.selfcheck.run_checks` and the commands ``treedyn simulate``, ``rollout``, ``check``.

Each takes ``progress``:

- ``None`` or ``False``: no bar, nothing called;
- ``True``: a tqdm bar on stderr, shown when stderr is a terminal and the run lasts over a second
  (off in logs, pipes and captured output);
- a ``tqdm`` object (``tqdm.tqdm(disable=False)`` to show it everywhere, ``tqdm.notebook.tqdm()``
  in Jupyter): moved to the run's progress (its ``total`` is set when it has none), not closed;
- a callable ``f(fraction)``: called now and then with the fraction done, in [0, 1].
"""

from __future__ import annotations

import sys

from tqdm import tqdm

#: seconds a run lasts before its bar (progress=True) appears
DELAY = 1.0


class Progress:
    """The callback ``f(fraction)`` that moves a tqdm bar of ``total`` units; ``close()`` ends
    it (only a bar made here is closed)."""

    def __init__(self, bar: tqdm, total: int, own: bool):
        self.bar, self.total, self.own = bar, total, own
        if bar.total is None:
            bar.reset(total=total)

    def __call__(self, fraction: float) -> None:
        target = min(self.total, max(0, int(round(float(fraction) * self.total))))
        if target > self.bar.n:
            self.bar.update(target - self.bar.n)

    def close(self) -> None:
        if self.own:
            self.bar.close()
        else:
            self.bar.refresh()


def progress_callback(progress, total: int, desc: str, unit: str):
    """``(callback, close)`` for a ``progress`` argument (see the module): ``callback`` is None
    when nothing is to be reported, ``close()`` ends a bar (a no-op otherwise). ``total``: the
    units of the run (steps, runs, states)."""
    if progress is None or progress is False:
        return None, _nothing
    if progress is True:
        bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False, delay=DELAY, disable=None)
        if bar.disable:  # stderr is not a terminal
            return None, _nothing
        p = Progress(bar, total, own=True)
        return p, p.close
    if isinstance(progress, tqdm):
        p = Progress(progress, total, own=False)
        return p, p.close
    if callable(progress):
        return progress, _nothing
    raise ValueError(
        f"argument 'progress' must be None, a bool, a tqdm bar or a callable f(fraction), got {type(progress).__name__}"
    )


def _nothing() -> None:
    pass
