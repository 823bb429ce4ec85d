"""A batch's files (`batch`): its rows, ``summary.csv``, ``index.html`` (self-contained in its
folder: inline style, no script, every link relative) and Gradescope's ``results.json``."""

from __future__ import annotations

import argparse
import csv
import html
import io
import json
import os
import urllib.parse
from dataclasses import dataclass, field

from ..output import atomic_path


@dataclass
class Job:
    """One image to check: its name (relative to DIR), file (None: missing) and settings."""

    name: str
    path: str | None
    args: argparse.Namespace
    command: str  # the flags and scene it is checked with, as a student would type them
    scene: str
    settings: object = None
    index: int = 0  # its place in the batch (names its report)


@dataclass
class Row:
    """A checked image: verdict ``match`` / ``differs`` / ``missing`` / ``unreadable``."""

    job: Job
    verdict: str
    text: str  # the check's whole summary, or what is wrong with the file
    mistakes: list = field(default_factory=list)
    ambiguous: bool = False
    z_max: float | None = None
    seconds: float = 0.0
    report: str | None = None  # relative to the output folder, "/"-separated
    json: str | None = None

    @property
    def line(self) -> str:
        """One line: the verdict's line and, when it differs, what it looks like."""
        lines = self.text.splitlines() or [self.verdict]
        more = f"; {lines[1].strip()}" if self.verdict == "differs" and len(lines) > 1 else ""
        return f"{self.job.name}: {lines[0]}{more}"


# -- the outputs ---------------------------------------------------------------------------------------
CSV_FIELDS = (
    "image",
    "command",
    "verdict",
    "mistakes",
    "ambiguous",
    "z_max",
    "summary",
    "report",
    "json",
    "seconds",
)


def write_csv(rows: list[Row], path: str) -> None:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(CSV_FIELDS)
    for r in rows:
        head = r.text.splitlines()[0] if r.text else ""
        w.writerow(
            [r.job.name, r.job.command, r.verdict, ";".join(r.mistakes), r.ambiguous, r.z_max, head]
            + [r.report or "", r.json or "", round(r.seconds, 2)]
        )
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            fh.write(buf.getvalue())


_CSS = """body{font-family:sans-serif;margin:1.5em}table{border-collapse:collapse;width:100%}
td,th{border:1px solid #ccc;padding:.4em;vertical-align:top;text-align:left}
tr.match td.v{background:#dfd}tr.differs td.v,tr.missing td.v,tr.unreadable td.v{background:#fdd}
pre{white-space:pre-wrap;margin:0;font-size:85%}img{max-width:600px;width:100%}code{font-size:90%}"""


def _href(rel: str) -> str:
    return html.escape(urllib.parse.quote(rel), quote=True)


def write_html(rows: list[Row], path: str) -> None:
    """index.html: one table row per image with its verdict, summary and report (relative links)."""
    e = html.escape
    counts = ", ".join(
        f"{sum(r.verdict == v for r in rows)} {v}" for v in ("match", "differs", "missing", "unreadable")
    )
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8"><link rel="icon" href="data:,">',
        f"<title>gi-check: {len(rows)} images</title><style>{_CSS}</style></head><body>",
        f"<h1>gi-check: {len(rows)} images</h1>",
        f'<p>{e(counts)}. The table as CSV: <a href="summary.csv">summary.csv</a>.</p>',
        "<table><thead><tr><th>image and command</th><th>verdict</th><th>what gi-check says</th>"
        "<th>report (student | reference | z of blocks)</th></tr></thead><tbody>",
    ]
    for r in rows:
        report = (
            f'<a href="{_href(r.report)}"><img src="{_href(r.report)}" alt="report of {e(r.job.name)}"></a>'
            f'<br><a href="{_href(r.json)}">JSON</a>'
            if r.report
            else ""
        )
        name = f"<code>{e(r.job.name)}</code><br><small>{e(r.job.command)}</small>"
        out.append(
            f'<tr class="{r.verdict}"><td>{name}</td><td class="v">{e(r.verdict)}</td>'
            f"<td><pre>{e(r.text)}</pre></td><td>{report}</td></tr>"
        )
    out.append("</tbody></table></body></html>\n")
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write("\n".join(out))


def write_gradescope(rows: list[Row], path: str, seconds: float) -> None:
    """Gradescope's autograder results.json (gradescope-autograders.readthedocs.io, "Autograder
    Specifications"): one test per render, 1 point if it matches, ``status`` passed / failed,
    the check's summary as the test's ``output``; the score is the tests' total."""
    tests = [
        {
            "name": f"{r.job.name} ({r.job.command})",
            "score": 1.0 if r.verdict == "match" else 0.0,
            "max_score": 1.0,
            "status": "passed" if r.verdict == "match" else "failed",
            "output": r.text,
            "extra_data": {"verdict": r.verdict, "mistakes": r.mistakes, "ambiguous": r.ambiguous},
        }
        for r in rows
    ]
    passed = sum(t["status"] == "passed" for t in tests)
    data = {
        "execution_time": round(seconds),
        "output": f"gi-check: {passed} of {len(tests)} required renders match the reference",
        "tests": tests,
    }
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(data, fh, indent=2)
            fh.write("\n")
