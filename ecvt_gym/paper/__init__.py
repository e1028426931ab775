"""Reproduction of the source paper's figure set: its cases, figures, claims and the report page.

``reproduce(out, fidelity="quick")`` writes the figures, ``index.html``, ``index.md`` and ``reproduce.json``
and returns a :class:`Reproduction`; ``ecvt-gym reproduce`` is its command line.  The modules:
:mod:`~ecvt_gym.paper.cases` (loading cases, the paper's phase-portrait speeds and labels, fidelity levels),
:mod:`~ecvt_gym.paper.figures`, :mod:`~ecvt_gym.paper.claims` (the paper's claims beside the measured trends)
and :mod:`~ecvt_gym.paper.report` (one document model rendered to Markdown and HTML).
"""

from __future__ import annotations

from ecvt_gym.paper import cases
from ecvt_gym.paper.cases import *  # noqa: F403 (the cases' public names are the package's)
from ecvt_gym.paper.claims import paper_claims
from ecvt_gym.paper.report import Document, reproduction_document, to_html, to_markdown
from ecvt_gym.paper.reproduction import Reproduction, reproduce

__all__ = [
    *cases.__all__,
    "Document",
    "Reproduction",
    "paper_claims",
    "reproduce",
    "reproduction_document",
    "to_html",
    "to_markdown",
]
