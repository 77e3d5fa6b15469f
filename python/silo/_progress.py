"""The progress of a long call: tqdm where it is installed (in a notebook
and in a terminal), else one line rewritten on stderr; or the user's
callable."""

from __future__ import annotations

import sys
from typing import Any, Callable, Union

#: ``None``: a bar when stderr is a terminal or in a notebook; ``True``:
#: always; ``False``: never; a callable: called as ``progress(done, total)``
#: on the calling thread (raising from it stops the run as Ctrl-C does).
Progress = Union[bool, None, Callable[[int, int], Any]]


def _in_notebook() -> bool:
    return "ipykernel" in sys.modules


class Bar:
    """Called as ``bar(done, total)`` by the extension; ``close()`` at the end."""

    def __init__(self, progress: Progress, unit: str, desc: str):
        self.callback = progress if callable(progress) else None
        if progress is None:
            stream = sys.stderr
            shown = _in_notebook() or bool(stream is not None and hasattr(stream, "isatty") and stream.isatty())
        else:
            shown = bool(progress) and self.callback is None
        self.shown, self.unit, self.desc = shown, unit, desc
        self.bar: Any = None
        self.line = False

    @property
    def wanted(self) -> bool:
        """Whether there is anything to call: without it, no Python runs
        while the call goes (Ctrl-C is then seen by the extension's own
        check of Python's signals)."""
        return self.callback is not None or self.shown

    def __call__(self, done: int, total: int) -> None:
        if self.callback is not None:
            self.callback(done, total)
            return
        if not self.shown:
            return
        if self.bar is None and not self.line:
            try:
                from tqdm.auto import tqdm
            except ImportError:
                self.line = True
            else:
                self.bar = tqdm(total=total, initial=done, desc=self.desc, unit=self.unit)
                return
        if self.bar is not None:
            self.bar.n = done
            self.bar.refresh()
        else:
            units = self.unit if self.unit.endswith("s") else self.unit + "s"
            sys.stderr.write(f"\r{self.desc}: {done}/{total} {units}")
            sys.stderr.flush()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.line:
            sys.stderr.write("\n")
            sys.stderr.flush()
