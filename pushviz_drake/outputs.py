"""Output files written all or nothing (``pushviz run``'s replay, figure, JSON, video)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path


class OutputPathError(ValueError):
    """An output path that cannot be written (named by its option)."""


class OutputFiles:
    """The run's output files, checked before the run and written all or nothing.

    Each file is written to a hidden temporary name beside its target (same suffix, so that
    the writers pick the format), and all are renamed into place only once every one is
    complete; on any failure the temporaries (and folders made for them) are removed.
    The options in ``folders`` name output folders (e.g. numbered frames): such a folder must
    not exist or be empty, and is filled under a temporary name too.
    """

    def __init__(self, requested: dict[str, str | None], *, folders: tuple = ()) -> None:
        self._paths = {option: Path(p) for option, p in requested.items() if p}
        self._folders = {option for option in folders if option in self._paths}
        self._temps: dict[str, Path] = {}
        self._made_dirs: list[Path] = []
        seen: dict[Path, str] = {}
        for option, path in self._paths.items():
            resolved = path.resolve()
            if resolved in seen:
                raise OutputPathError(f"{seen[resolved]} and {option}: the same file {path}")
            seen[resolved] = option
            if option in self._folders:
                if path.exists() and not path.is_dir():
                    raise OutputPathError(f"{option}: {path} is a file, not a folder")
                if path.is_dir() and any(path.iterdir()):
                    raise OutputPathError(f"{option}: {path} is a folder that is not empty")
            elif path.is_dir():
                raise OutputPathError(f"{option}: {path} is a folder")
            ancestor = resolved.parent
            while not ancestor.exists():
                ancestor = ancestor.parent
            if not ancestor.is_dir() or not os.access(ancestor, os.W_OK | os.X_OK):
                raise OutputPathError(f"{option}: cannot write {path} ({ancestor} is not a "
                                  "writable folder)")

    def requested(self, option: str) -> bool:
        """Whether ``option``'s file (or folder) was asked for."""
        return option in self._paths

    def temp(self, option: str):
        """The temporary path to write ``option``'s file to (its folders are created)."""
        path = self._paths[option]
        missing = []
        parent = path.parent
        while not parent.exists():
            missing.append(parent)
            parent = parent.parent
        for folder in reversed(missing):
            folder.mkdir()
            self._made_dirs.append(folder)
        temp = path.with_name(f".{path.stem}.partial-{os.getpid()}{path.suffix}")
        self._temps[option] = temp
        if option in self._folders:
            temp.mkdir(exist_ok=True)
        return temp

    def commit(self) -> list:
        """Rename every temporary into place; return the final paths."""
        for option, temp in self._temps.items():
            if option in self._folders and self._paths[option].is_dir():
                self._paths[option].rmdir()  # empty (checked); os.replace needs it gone
            os.replace(temp, self._paths[option])
        self._temps.clear()
        self._made_dirs.clear()
        return list(self._paths.values())

    def discard(self) -> None:
        """Remove what was written (nothing after :meth:`commit`)."""
        for temp in self._temps.values():
            if temp.is_dir():
                shutil.rmtree(temp, ignore_errors=True)
            else:
                temp.unlink(missing_ok=True)
        for folder in reversed(self._made_dirs):
            try:
                folder.rmdir()
            except OSError:
                pass
        self._temps.clear()
        self._made_dirs.clear()
