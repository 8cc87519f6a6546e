"""Progress bars for the command-line tool and the demo (issue 9: on anything that can take more
than two seconds; quiet by default when not on a terminal).

``track(iterable, description)`` yields the items of ``iterable``; when standard error is a
terminal (or ``BLENDSPLINE_PROGRESS=1``) it draws a tqdm bar there, otherwise it draws nothing
(``BLENDSPLINE_PROGRESS=0`` silences it on a terminal too).  tqdm's own ``delay`` keeps the bar
hidden for work that ends within two seconds.
"""

from __future__ import annotations

import os
import sys
from typing import Iterable, Iterator, TypeVar

T = TypeVar("T")

__all__ = ["track", "enabled"]

SHOW_AFTER_SECONDS = 2.0


def enabled(stream=None) -> bool:
    """Whether bars are drawn: ``BLENDSPLINE_PROGRESS`` (1/0) if set, else whether ``stream``
    (default standard error) is a terminal."""
    flag = os.environ.get("BLENDSPLINE_PROGRESS", "").strip().lower()
    if flag in ("1", "true", "yes", "on"):
        return True
    if flag in ("0", "false", "no", "off"):
        return False
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def track(iterable: Iterable[T], description: str, total: int | None = None) -> Iterator[T]:
    """The items of ``iterable``, with a progress bar on standard error when :func:`enabled`."""
    if not enabled():
        yield from iterable
        return
    from tqdm import tqdm

    if total is None:
        try:
            total = len(iterable)  # type: ignore[arg-type]
        except TypeError:
            total = None
    bar = tqdm(iterable, desc=description, total=total, file=sys.stderr, delay=SHOW_AFTER_SECONDS,
               leave=False, unit="step", dynamic_ncols=True)
    try:
        yield from bar
    finally:
        bar.close()
