"""One document model for the reproduction's index page, rendered to Markdown (``index.md``) and HTML.

A :class:`Document` is a title and a list of blocks: :class:`Heading`, :class:`Paragraph`, :class:`Table`
and :class:`Image`.  :func:`reproduction_document` builds it from a reproduction's numbers once;
:func:`to_markdown` and :func:`to_html` only lay it out, so the two pages cannot say different things.
Paragraph text may mark ``**strong**`` words (kept in Markdown, ``<strong>`` in HTML).
"""

from __future__ import annotations

import html
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

__all__ = [
    "CLASS_GROUPS",
    "Document",
    "Heading",
    "Image",
    "Paragraph",
    "Table",
    "reproduction_document",
    "to_html",
    "to_markdown",
]

#: Motion groups of the class-share table, in column order (the diagram's colour groups).
CLASS_GROUPS = ("1T", "2T", "3T", "4T", "5-8T", "9-32T", "QP", "chaos", "?")


@dataclass(frozen=True)
class Heading:
    text: str
    level: int = 2


@dataclass(frozen=True)
class Paragraph:
    text: str


@dataclass(frozen=True)
class Table:
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]


@dataclass(frozen=True)
class Image:
    file: str
    alt: str


Block = Heading | Paragraph | Table | Image


@dataclass(frozen=True)
class Document:
    title: str
    blocks: tuple[Block, ...]
    html_title: str = ""


# ----- rendering --------------------------------------------------------------------------------------------


def _inline_html(text: str) -> str:
    """``text`` HTML-escaped, its ``**strong**`` words in ``<strong>``."""
    return re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", html.escape(text))


def _markdown_table(table: Table) -> str:
    lines = ["| " + " | ".join(table.header) + " |", "|" + "---|" * len(table.header)]
    lines += ["| " + " | ".join(row) + " |" for row in table.rows]
    return "\n".join(lines) + "\n"


def _html_table(table: Table) -> str:
    lines = ["<table><tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in table.header) + "</tr>"]
    lines += ["<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in table.rows]
    return "\n".join(lines) + "\n</table>"


class _Layouts(NamedTuple):
    """The two layouts of one block type: Markdown (ends in a newline) and HTML (text escaped)."""

    markdown: Callable[[Any], str]
    html: Callable[[Any], str]


#: Each block type's Markdown and HTML side by side, so that no block type has one without the other.
_LAYOUTS: dict[type, _Layouts] = {
    Heading: _Layouts(
        lambda heading: f"{'#' * heading.level} {heading.text}\n",
        lambda heading: f"<h{heading.level}>{html.escape(heading.text)}</h{heading.level}>",
    ),
    Paragraph: _Layouts(
        lambda paragraph: f"{paragraph.text}\n", lambda paragraph: f"<p>{_inline_html(paragraph.text)}</p>"
    ),
    Image: _Layouts(
        lambda image: f"![{image.alt}]({image.file})\n",
        lambda image: f"<img src='{html.escape(image.file)}' alt='{html.escape(image.alt)}'>",
    ),
    Table: _Layouts(_markdown_table, _html_table),
}


def to_markdown(doc: Document) -> str:
    """The document as Markdown: a blank line after every block."""
    return "\n".join([f"# {doc.title}\n", *(_LAYOUTS[type(b)].markdown(b) for b in doc.blocks)])


_STYLE = (
    "<style>body{font-family:sans-serif;max-width:1200px;margin:auto}table{border-collapse:collapse}"
    "td,th{border:1px solid #bbb;padding:2px 6px;font-size:13px}img{max-width:100%}</style>"
)


def to_html(doc: Document) -> str:
    """The document as one self-contained HTML page (images by relative file name)."""
    head = (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(doc.html_title or doc.title)}"
        f"</title>\n{_STYLE}</head><body>"
    )
    body = [f"<h1>{html.escape(doc.title)}</h1>", *(_LAYOUTS[type(b)].html(b) for b in doc.blocks)]
    return "\n".join([head, *body, "</body></html>"])


# ----- the reproduction's page ------------------------------------------------------------------------------


def _class_share_rows(counts: dict[str, dict[str, dict[str, int]]]) -> tuple[tuple[str, ...], ...]:
    rows = []
    for key, per_dir in counts.items():
        for direction, c in per_dir.items():
            total = max(sum(c.values()), 1)
            rows.append((key, direction, *(f"{100.0 * c.get(g, 0) / total:.0f}" for g in CLASS_GROUPS)))
    return tuple(rows)


def _phase_rows(phase_points: dict[str, list[dict[str, Any]]]) -> tuple[tuple[str, ...], ...]:
    rows = []
    for key, points in phase_points.items():
        for r in points:
            k = "" if r["zero_one_k"] is None else f"{r['zero_one_k']:.2f}"
            lam = "" if r["lyapunov_per_mesh_period"] is None else f"{r['lyapunov_per_mesh_period']:.3f}"
            rows.append(
                (
                    key,
                    f"{r['speed_rpm']:.0f}",
                    f"{r['torque_nm']:.0f}",
                    r["paper_label"] or "-",
                    r["label"],
                    k,
                    lam,
                )
            )
    return tuple(rows)


def reproduction_document(report: dict[str, Any]) -> Document:
    """The index page of a reproduction from its report dictionary (:meth:`Reproduction.to_dict`)."""
    fid = report["fidelity"]
    intro = (
        f"Fidelity **{report['fidelity_name']}**: {fid['n_speeds']} speeds per sweep over 2000-16000 rpm, "
        f"{fid['n_transient']} transient + {fid['n_record']} recorded mesh periods per speed (state "
        f"continued from speed to speed), sweeps {fid['direction']}, Lyapunov exponent: {fid['lyapunov']}; "
        f"phase portraits from the static state with {fid['phase_n_transient']} + {fid['phase_n_record']} "
        "periods.  "
        f"Total wall time {report['wall_time_s']:.0f} s.  The gear pair is the MODEL.md stand-in for the "
        "paper's lost Table 1, so trends, not numbers, are comparable."
    )
    blocks: list[Block] = [
        Paragraph(intro),
        Heading("The paper's claims beside this run"),
        Table(("paper", "this run"), tuple((r["claim"], r["here"]) for r in report["trends"])),
        Heading("Motion class shares per sweep (% of speeds)"),
        Table(("case", "sweep", *CLASS_GROUPS), _class_share_rows(report["class_counts"])),
        Heading("Figures"),
    ]
    for fig in report["figures"]:
        blocks += [
            Heading(fig["title"], level=3),
            Paragraph(f"{fig['caption']} (wall time {fig['wall_time_s']:.1f} s)"),
            Image(fig["file"], fig["title"]),
        ]
    agree = report["phase_agreement"]
    blocks += [
        Heading("Phase portraits: the paper's labels beside ours"),
        Table(
            ("case", "speed (rpm)", "torque (N m)", "paper", "here", "0-1 K", "lambda per mesh period"),
            _phase_rows(report["phase_points"]),
        ),
        Paragraph(
            f"Same label as the paper at {agree['same']} of {agree['labelled']} labelled points (the gear "
            "data differ, so windows shift in speed; a match of the trend matters more than point-by-point "
            "labels)."
        ),
    ]
    return Document(
        "ecvt-gym: reproduction of the paper's figure set", tuple(blocks), html_title="ecvt-gym reproduction"
    )
