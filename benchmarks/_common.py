"""Shared pieces of the benchmark scripts: the measure record, timing, machine information, tables."""

from __future__ import annotations

import argparse
import importlib
import math
import os
import platform
import subprocess
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]


@dataclass
class Measure:
    """One line of a benchmark table.

    :param section: which benchmark (``core``, ``sweep``, ``env``, ``startup``).
    :param name: what was measured.
    :param value: the number.
    :param unit: its unit.
    :param reference: what it is compared with (empty: nothing).
    :param ratio: reference / value for costs (how many times faster), or value / reference where stated.
    :param target: the issue's target, in words (empty: none).
    :param met: True / False against the target, None without one.
    :param note: how it was measured, or why a target is missed.
    """

    section: str
    name: str
    value: float
    unit: str
    reference: str = ""
    ratio: float | None = None
    target: str = ""
    met: bool | None = None
    note: str = ""

    def as_dict(self) -> dict:
        return asdict(self)


def best_time(fn: Callable[[], object], repeats: int) -> float:
    """Best wall time (s) of ``repeats`` calls of ``fn`` (the least disturbed run on a shared machine)."""
    best = math.inf
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def load_average() -> tuple[float, float, float]:
    """The 1, 5 and 15 minute load averages (processes wanting a CPU)."""
    try:
        return os.getloadavg()
    except OSError:  # pragma: no cover - not on Linux
        return (math.nan, math.nan, math.nan)


def cpu_model() -> str:
    """CPU model name from /proc/cpuinfo (or platform.processor())."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:  # pragma: no cover
        pass
    return platform.processor() or "unknown"


def nominal_clock_mhz() -> float:
    """The clock /proc/cpuinfo reports (on a VM: the TSC rate, not the running clock)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("cpu MHz"):
                    return float(line.split(":", 1)[1])
    except (OSError, ValueError):  # pragma: no cover
        pass
    return math.nan


def versions() -> dict[str, str]:
    """Versions of Python and of the libraries the benchmarks touch."""
    out = {"python": platform.python_version()}
    for name in ("numpy", "numba", "scipy", "gymnasium", "stable_baselines3", "torch", "ecvt_gym"):
        try:
            out[name] = str(importlib.import_module(name).__version__)
        except Exception:  # noqa: BLE001 - an absent optional package is reported, not fatal
            out[name] = "not installed"
    return out


def git_commit() -> str:
    """Short commit of the working tree (with ``+dirty`` when files are modified)."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=REPO_ROOT, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=REPO_ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        return head + ("+dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def machine_info() -> dict[str, object]:
    """Everything the results file states about where it was measured."""
    return {
        "cpu": cpu_model(),
        "logical_cpus": os.cpu_count(),
        "nominal_mhz": nominal_clock_mhz(),
        "load_average": load_average(),
        "platform": platform.platform(),
        "versions": versions(),
        "commit": git_commit(),
    }


def format_value(value: float) -> str:
    """A number with 3-4 significant digits, plain where readable."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    a = abs(value)
    if a == 0.0:
        return "0"
    if a >= 1e6 or a < 1e-3:
        return f"{value:.3g}"
    if a >= 100:
        return f"{value:,.0f}"
    if a >= 10:
        return f"{value:.1f}"
    return f"{value:.3g}"


def _met_text(met: bool | None) -> str:
    return "" if met is None else ("met" if met else "MISSED")


def print_table(measures: list[Measure], title: str) -> None:
    """Print the measures as a fixed-width table."""
    rows = [
        (
            m.name,
            f"{format_value(m.value)} {m.unit}",
            m.reference,
            "" if m.ratio is None else f"{format_value(m.ratio)}x",
            m.target,
            _met_text(m.met),
        )
        for m in measures
    ]
    head = ("measure", "value", "reference", "ratio", "target", "")
    widths = [max(len(str(r[i])) for r in [head, *rows]) for i in range(len(head))]
    widths = [min(w, 60) for w in widths]
    print(f"\n== {title} ==")
    print("  ".join(str(h).ljust(w) for h, w in zip(head, widths, strict=True)))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print("  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)))
    notes = [m for m in measures if m.note]
    for m in notes:
        print(f"  * {m.name}: {m.note}")


def markdown_table(measures: list[Measure]) -> str:
    """The measures as a GitHub markdown table (notes in the last column)."""
    lines = [
        "| measure | value | reference | ratio | target | | how / why |",
        "|---|---|---|---|---|---|---|",
    ]
    for m in measures:
        ratio = "" if m.ratio is None else f"{format_value(m.ratio)}x"
        met = "" if m.met is None else ("met" if m.met else "**missed**")
        note = m.note.replace("|", "/").replace("\n", " ")
        lines.append(
            f"| {m.name} | {format_value(m.value)} {m.unit} | {m.reference} | {ratio} | {m.target} | {met} "
            f"| {note} |"
        )
    return "\n".join(lines)


def quick_parser(description: str) -> argparse.ArgumentParser:
    """The argument parser every benchmark script shares (``--quick``)."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--quick", action="store_true", help="short runs: a smoke test of the script")
    return parser


def run_script(run: Callable[..., list[Measure]], doc: str, title: str) -> list[Measure]:
    """The command line of a benchmark script: parse ``--quick``, run, print the table; returns the measures.

    :param run: the script's ``run(quick=...)``.
    :param doc: the script's module docstring (its first line is the ``--help`` description).
    :param title: the table's title.
    """
    args = quick_parser(doc.splitlines()[0]).parse_args()
    measures = run(quick=args.quick)
    print_table(measures, title)
    return measures
