"""The one progress bar of the package: tqdm on stderr, made at the first report (so the
set-up prints nothing), off when not wanted. The CLI's runs, the reproduce job, the study
and the sweeps all show theirs through :class:`ProgressBar`; a line for the user goes to
stderr through :func:`say`.

stderr may be gone: closed (``2>&-``: ``sys.stderr`` is ``None``) or a pipe whose reader
left (a write raises ``BrokenPipeError``). Neither stops the work: the bar turns itself off
at its first failed write, and :func:`say` drops the line."""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["ProgressBar", "say"]

#: What a write to a gone stream raises: OSError (EPIPE, EBADF, EIO), ValueError (closed).
_GONE = (OSError, ValueError)


def say(text: str) -> bool:
    """Write ``text`` on stderr as one line (its whitespace runs, newlines included, made one
    space); ``False`` (the line dropped) when stderr is closed or broken."""
    stream = sys.stderr
    if stream is None:
        return False
    try:
        stream.write(" ".join(text.split()) + "\n")
        stream.flush()
    except _GONE:
        return False
    return True


class _Guarded:
    """stderr as tqdm writes it: the first write or flush that fails marks it ``gone`` and
    the stream ignores every later one (the bar it draws is then turned off)."""

    def __init__(self, stream: Any) -> None:
        self.stream = stream
        self.gone = stream is None

    def write(self, text: str) -> int:
        if not self.gone:
            try:
                return int(self.stream.write(text))
            except _GONE:
                self.gone = True
        return len(text)

    def flush(self) -> None:
        if not self.gone:
            try:
                self.stream.flush()
            except _GONE:
                self.gone = True

    def __getattr__(self, name: str) -> Any:  # encoding, isatty, fileno: tqdm's questions
        if name == "stream":  # not set yet (a copy): no recursion
            raise AttributeError(name)
        return getattr(self.stream, name)


class ProgressBar:
    """A bar of ``unit`` items (``total`` of them, ``initial`` already done).

    Use it as a run's ``progress(done, total)`` callback (absolute counts: the total is
    taken from the first call when none was given), or :meth:`advance` it by a count; per
    named part, :meth:`part` gives a callback that adds that part's progress to the bar.
    """

    def __init__(
        self,
        unit: str,
        total: int | None = None,
        *,
        initial: int = 0,
        enabled: bool = True,
        unit_scale: bool = False,
    ) -> None:
        self.unit, self.total, self.initial = unit, total, initial
        self.enabled, self.unit_scale = enabled, unit_scale
        self.bar: Any = None
        self.done = initial
        self._out: _Guarded | None = None
        self._parts: dict[str, int] = {}

    def _ensure(self, total: int | None) -> Any:
        if self.bar is None and self.enabled:
            from tqdm import tqdm

            self._out = _Guarded(sys.stderr)
            self.bar = tqdm(
                total=self.total if self.total is not None else total,
                initial=self.initial,
                unit=self.unit,
                unit_scale=self.unit_scale,
                file=self._out,
                dynamic_ncols=True,
                smoothing=0.1,
                disable=self._out.gone,
            )
            self._check()
        return self.bar

    def _check(self) -> None:
        """Turn the bar off once stderr is gone (its later updates draw nothing)."""
        if self._out is not None and self._out.gone and self.bar is not None:
            self.bar.disable = True

    def __call__(self, done: int, total: int) -> None:
        """``done`` of ``total`` items (absolute)."""
        self.advance(done - self.done, total=total)

    def advance(
        self, n: int = 1, *, total: int | None = None, postfix: Mapping[str, int] | None = None
    ) -> None:
        """``n`` more items; ``postfix``: counts shown after the bar (e.g. ``{"ok": 3}``)."""
        self.done += n
        bar = self._ensure(total)
        if bar is not None:
            if postfix:
                bar.set_postfix(refresh=False, **postfix)
            bar.update(n)
            self._check()

    def part(self, name: str) -> Callable[[int, int], None] | None:
        """The progress callback of the part ``name`` (``None`` when the bar is off)."""
        if not self.enabled:
            return None
        bar = self._ensure(None)
        bar.set_description(name)
        self._check()
        self._parts[name] = 0

        def update(done: int, total: int) -> None:
            self.advance(done - self._parts[name])
            self._parts[name] = done

        return update

    def finish_part(self, name: str, total: int) -> None:
        """The part ``name`` of ``total`` items is done (what its callback did not count)."""
        self.advance(total - self._parts.get(name, 0))
        self._parts[name] = total

    def stage(self, text: str) -> None:
        """Show ``text`` as the bar's description, redrawn at once: a stage that the counted
        items do not measure (e.g. "figures and playbacks 3/14" after the runs)."""
        if not self.enabled:
            return
        bar = self._ensure(None)
        bar.set_description_str(text, refresh=True)
        self._check()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self._check()
