"""The output of a command: its folder (``--out``), the staging of its files, its JSON summary (``--json``).

Every command that writes files takes ``--out`` (``train``: ``--log-dir``), default
``out/<command>``.  The folder is checked before any work starts: a path that names a file, cannot be created
or cannot be written is refused with one line (``ecvt-gym <cmd>: error: --out PATH: <reason>``, exit 2).  The
files of a run are written into a staging folder beside the target, ``<out>.partial-<pid>/`` (inside the
target, ``<out>/.partial-<pid>/``, when the target's parent cannot be written), and moved into ``<out>`` one
by one (``os.replace``, atomic per file) only once the whole run has succeeded, replacing the files of the
same names from a previous run.  An interrupted run therefore never mixes its files with a previous one:
Ctrl-C leaves ``<out>`` as it was, keeps what was written in the staging folder and prints one line
(``interrupted; partial results in <staging>`` or ``interrupted; nothing written``), exit status 130.  A run
that fails with an error removes its staging folder.  ``train`` is the exception: its run directory is its
own resume point (checkpoints, ``run.json``), so it is written in place and only checked beforehand.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "CommandInterrupted",
    "OutputFolder",
    "add_out_argument",
    "add_output_arguments",
    "check_writable_folder",
    "default_out",
    "print_json",
    "remove_empty_folders",
    "staged_output",
    "write_json",
]


class CommandInterrupted(KeyboardInterrupt):
    """Ctrl-C during a command; ``args[0]`` is the one line that says what was kept."""


def default_out(command: str) -> Path:
    """The default output folder of a command: ``out/<command>``."""
    return Path("out") / command


def add_out_argument(parser: argparse.ArgumentParser, command: str) -> None:
    """``--out`` with the default ``out/<command>`` and the staging rule in its help."""
    parser.add_argument(
        "--out",
        type=Path,
        default=default_out(command),
        help=f"output folder (default {default_out(command)}); files are staged in OUT.partial-PID/ and "
        "moved in when the run has finished",
    )


def add_output_arguments(
    parser: argparse.ArgumentParser, command: str, json_help: str = "print the summary as one JSON object"
) -> None:
    """``--out`` (:func:`add_out_argument`) and ``--json`` (the summary printed as JSON instead of text)."""
    add_out_argument(parser, command)
    parser.add_argument("--json", action="store_true", help=json_help)


def _refuse(option: str, path: Path, reason: str) -> ValueError:
    return ValueError(f"{option} {path}: {reason}")


def _os_reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def check_writable_folder(path: str | Path, option: str = "--out") -> tuple[Path, list[Path]]:
    """Create ``path`` (with its parents) if needed and prove a file can be written into it.

    :return: the folder and the folders this call created (outermost first), so an empty result can be undone.
    :raises ValueError: one line naming the option, the path and the reason.
    """
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise _refuse(option, folder, "is a file, not a folder")
    missing: list[Path] = []
    probe = folder
    while not probe.exists():
        missing.append(probe)
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise _refuse(option, folder, f"cannot create the folder: {probe} is a file")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _refuse(option, folder, f"cannot create the folder: {_os_reason(exc)}") from None
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        remove_empty_folders(missing)
        raise _refuse(option, folder, f"cannot write into the folder: {_os_reason(exc)}") from None
    return folder, missing[::-1]


def remove_empty_folders(created: list[Path]) -> None:
    """Remove the folders of ``created`` that are empty, innermost first."""
    for folder in sorted(created, key=lambda p: len(p.parts), reverse=True):
        try:
            folder.rmdir()
        except OSError:
            pass


class OutputFolder:
    """The target folder of a command and the staging folder its files are written into first.

    :param target: the folder the files end in.
    :param option: the option that named it (for messages).
    """

    def __init__(self, target: str | Path, option: str = "--out") -> None:
        self.option = option
        self.target, self._created = check_writable_folder(target, option)
        absolute = Path(os.path.abspath(self.target))
        beside = absolute.parent / f"{absolute.name}.partial-{os.getpid()}"
        try:
            beside.mkdir()
            self.staging = beside
        except OSError:
            inside = self.target / f".partial-{os.getpid()}"
            try:
                inside.mkdir()
            except OSError as exc:
                remove_empty_folders(self._created)
                raise _refuse(
                    option, self.target, f"cannot create a staging folder: {_os_reason(exc)}"
                ) from None
            self.staging = inside

    def path(self, name: str) -> Path:
        """Where to write the file ``name`` now (in the staging folder)."""
        return self.staging / name

    def final(self, name: str) -> Path:
        """The path the file ``name`` will have once the run is committed."""
        return self.target / name

    def _staged_files(self) -> list[Path]:
        return sorted(p for p in self.staging.rglob("*") if not p.is_dir())

    def commit(self) -> list[Path]:
        """Move every staged file into the target (replacing same-named files); return the final paths."""
        moved = []
        for src in self._staged_files():
            dest = self.target / src.relative_to(self.staging)
            dest.parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, dest)
            moved.append(dest)
        shutil.rmtree(self.staging, ignore_errors=True)
        return moved

    def abandon(self, keep_partial: bool) -> str:
        """Give the run up: keep the staged files (``keep_partial``) or remove them; say what is left."""
        if keep_partial and self._staged_files():
            return f"interrupted; partial results in {self.staging}"
        shutil.rmtree(self.staging, ignore_errors=True)
        remove_empty_folders(self._created)
        return "interrupted; nothing written"


@contextmanager
def staged_output(target: str | Path, option: str = "--out") -> Iterator[OutputFolder]:
    """Check ``target``, yield its :class:`OutputFolder`; commit on success, abandon on any exception.

    Ctrl-C inside the block becomes :class:`CommandInterrupted` carrying the line to print.  A failure while
    the files are moved in (Ctrl-C, a full disk) leaves the files not yet moved in the staging folder.
    """
    folder = OutputFolder(target, option)
    try:
        yield folder
    except KeyboardInterrupt:
        raise CommandInterrupted(folder.abandon(keep_partial=True)) from None
    except BaseException:
        folder.abandon(keep_partial=False)
        raise
    try:
        folder.commit()
    except KeyboardInterrupt:
        raise CommandInterrupted(
            f"interrupted while moving the files into {folder.target}; the rest are in {folder.staging}"
        ) from None


# ----- the JSON summary -------------------------------------------------------------------------------------


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (np.generic,)):
        return _plain(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(path: Path, summary: dict[str, Any]) -> dict[str, Any]:
    """Write ``summary`` (numpy values made plain, non-finite as null); return the plain copy."""
    plain = _plain(summary)
    Path(path).write_text(json.dumps(plain, indent=2))
    return plain


def print_json(summary: Any) -> None:
    """``--json``: the summary as one indented JSON object on standard output."""
    json.dump(summary, sys.stdout, indent=2)
    sys.stdout.write("\n")
