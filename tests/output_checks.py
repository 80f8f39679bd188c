"""Checks every study's outputs must pass (issue 13): used by the studies' tests.

- :func:`assert_no_type3_fonts`: ``pdffonts`` (poppler-utils) finds no Type 3 font in
  any PDF of the folder (journal and conference PDF checkers reject them).
- :func:`assert_no_roundoff`: no CSV cell holds a float with more than 10
  significant digits (round-off such as 5.590000000000001 or 2.2700000000000014).
"""

from __future__ import annotations

import csv
import re
import shutil
import subprocess
from pathlib import Path

import pytest

_FLOAT = re.compile(r"^[-+]?(\d+\.\d*|\.\d+|\d+)([eE][-+]?\d+)?$")


def significant_digits(cell: str) -> int:
    """Significant digits of a decimal literal ("0.00120" -> 3, "5.590000000000001" -> 16)."""
    mant = re.split(r"[eE]", cell.lstrip("+-"))[0].replace(".", "")
    return len(mant.lstrip("0").rstrip("0")) if "." in cell.split("e")[0].split("E")[0] \
        else len(mant.lstrip("0"))


def assert_no_roundoff(folder: Path, max_digits: int = 10) -> int:
    """Every float cell of every CSV under ``folder`` has <= ``max_digits`` significant
    digits; returns the number of cells checked (so a caller can see it ran)."""
    n, bad = 0, []
    for path in sorted(Path(folder).rglob("*.csv")):
        if ".cache" in path.parts:
            continue
        with path.open(newline="") as fh:
            for row in csv.reader(fh):
                for cell in row:
                    if _FLOAT.match(cell) and not cell.lstrip("+-").isdigit():
                        n += 1
                        if significant_digits(cell) > max_digits:
                            bad.append(f"{path.name}: {cell}")
    assert not bad, f"{len(bad)} round-off cells, e.g. {bad[:5]}"
    return n


def assert_no_type3_fonts(folder: Path) -> int:
    """``pdffonts`` lists no Type 3 font in any PDF under ``folder``; returns the number
    of PDFs checked. Skips (with the reason) where poppler-utils is not installed."""
    exe = shutil.which("pdffonts")
    if exe is None:
        pytest.skip("pdffonts (Debian package poppler-utils) is not installed")
    pdfs = sorted(Path(folder).rglob("*.pdf"))
    bad = []
    for pdf in pdfs:
        out = subprocess.run([exe, str(pdf)], capture_output=True, text=True, check=True).stdout
        if re.search(r"\bType 3\b", out):
            bad.append(pdf.name)
    assert not bad, f"Type 3 fonts in {bad}"
    return len(pdfs)


def assert_outputs_publishable(folder: Path) -> None:
    """Both checks, and at least one CSV float and one PDF were checked."""
    assert assert_no_roundoff(folder) > 0
    assert assert_no_type3_fonts(folder) > 0
