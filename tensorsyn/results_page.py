"""One results page per thesis chapter, written by ``launchers/report.py report=thesis`` from run dirs.

A chapter's report module returns :class:`PagePart` s (its tables, the verdicts of the thesis' claims
by :func:`tensorsyn.stats.judge`, the departures from the thesis' protocol with their measured effect,
and the commands that made the runs); :func:`write_page` renders them into one markdown page. Every
number on a page comes from a run dir: nothing is typed in by hand.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from tensorsyn.runs import atomic_write_text
from tensorsyn.stats import Verdict


@dataclass(frozen=True)
class Departure:
    """One row of a chapter's protocol table: the thesis' rule, our default, a kept variant."""

    section: str        # thesis section, e.g. "4.2.2"
    thesis: str         # the thesis' rule, in words
    default: str        # what we run by default (the faithful translation)
    variant: str = ""   # the config override of a kept departure, e.g. "controller.release_test=net"
    effect: str = "not measured"  # its measured effect, computed from run dirs by the part's builder


@dataclass
class PagePart:
    """What one experiment contributes to a chapter page."""

    title: str
    tables: list[tuple[str, str]] = field(default_factory=list)   # (heading, markdown table or text)
    verdicts: list[Verdict] = field(default_factory=list)
    departures: list[Departure] = field(default_factory=list)
    commands: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


VERDICT_RULE = ("Verdict rule: a claim *holds* or is *reversed* only when the 95% interval of the claimed "
                "difference excludes 0; otherwise it is *unresolved* (n and the interval given); *not answerable "
                "here* names why this world cannot answer it. Intervals are over training seeds unless the unit says "
                "otherwise; methods are compared on the same seeds and draws (paired).")


def departures_table(rows: list[Departure]) -> str:
    lines = ["| thesis section | thesis' rule | our default | kept variant (override) | measured effect of the variant |",
             "|---|---|---|---|---|"]
    lines += [f"| {d.section} | {d.thesis} | {d.default} | {f'`{d.variant}`' if d.variant else '-'} | {d.effect} |"
              for d in rows]
    return "\n".join(lines)


def render(title: str, intro: str, parts: list[PagePart], command: str = "launchers/report.py report=thesis") -> str:
    out = [f"# {title}", "", f"*Written by `python {command}`; do not edit by hand.*", "",
           intro, "", VERDICT_RULE, ""]
    departures = [d for p in parts for d in p.departures]
    if departures:
        out += ["## The thesis' protocol and our departures", "", departures_table(departures), ""]
    for part in parts:
        out += [f"## {part.title}", ""]
        if part.commands:
            out += ["```bash", *part.commands, "```", ""]
        for heading, body in part.tables:
            out += [f"### {heading}", "", body, ""]
        if part.verdicts:
            out += ["### Verdicts", "", *(v.markdown() for v in part.verdicts), ""]
        out += [*part.notes, ""] if part.notes else []
    return "\n".join(out).rstrip() + "\n"


def write_page(path: str | Path, title: str, intro: str, parts: list[PagePart],
               command: str = "launchers/report.py report=thesis") -> Path:
    """``command``: the report command named at the top of the page (the one that rewrites it)."""
    return atomic_write_text(Path(path), render(title, intro, parts, command))
