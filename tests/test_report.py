"""The run report: every link and image resolves; missing, incomplete and stale
studies are reported, never a crash."""

import base64
import json
from html.parser import HTMLParser
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from pegvib_opt.cli import main as cli_main
from pegvib_opt.runs import _io
from pegvib_opt.runs.report import STUDIES, collect, render_html, write_report


class _Refs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.hrefs, self.srcs = [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "a" and "href" in a:
            self.hrefs.append(a["href"])
        if tag == "img":
            self.srcs.append(a["src"])


def _study(folder: Path, commit: str, *, manifest: bool = True) -> None:
    folder.mkdir(parents=True)
    pd.DataFrame({"claim": ["x"], "paper": ["1 s"], "ours": ["1.0 s"], "verdict": ["reproduced"],
                  "rule": ["paper_precision"], "reason": ["r"]}).to_csv(
        folder / "reproduction.csv", index=False)
    pd.DataFrame({"a_mm": [1.5]}).to_csv(folder / "data.csv", index=False)
    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1])
    for ext in ("png", "pdf"):
        fig.savefig(folder / f"fig3_10.{ext}")
    plt.close(fig)
    (folder / "provenance.json").write_text(json.dumps(
        {"study": folder.name, "git_commit": commit, "package_version": "0.1.0",
         "created_utc": "2026-12-14T10:00:00+00:00", "wall_time_s": 1.0, "seeds": {"a": 1}}))
    if manifest:
        _io.write_manifest(folder, files=[p for p in folder.iterdir() if p.name != "manifest.json"])


def test_links_and_images_resolve_and_states_are_reported(tmp_path):
    root = tmp_path / "results"
    _study(root / "frequency_ratio", "abc123")
    _study(root / "engagement", "abc123", manifest=False)
    _study(root / "impact", "old999")
    rep = collect(root, current_commit="abc123", current_version="0.1.0")
    status = {s.info.folder: s.status for s in rep.studies}
    assert status["frequency_ratio"] == "ok"
    assert status["engagement"] == "incomplete"
    assert status["impact"] == "stale"
    assert status["placement"] == "missing" and status["codesign"] == "missing"
    page = render_html(rep)
    refs = _Refs()
    refs.feed(page)
    assert refs.hrefs and refs.srcs
    for h in refs.hrefs:
        if h.startswith("#"):
            assert f'id="{h[1:]}"' in page
        else:
            assert not h.startswith(("http:", "https:", "//")), h  # no network
            assert (root / h).is_file(), h
    for s in refs.srcs:
        assert s.startswith("data:image/png;base64,")
        assert base64.b64decode(s.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    # a file changed after the run makes the study incomplete
    (root / "frequency_ratio" / "data.csv").write_text("a_mm\n2\n")
    rep = collect(root, current_commit="abc123", current_version="0.1.0")
    fr = next(s for s in rep.studies if s.info.folder == "frequency_ratio")
    assert fr.status == "incomplete" and "data.csv" in fr.problems[0]


def test_written_elsewhere_links_stay_relative_to_the_page(tmp_path):
    root = tmp_path / "results"
    _study(root / "frequency_ratio", "abc123")
    page_path = write_report(root, tmp_path / "elsewhere" / "r.html")
    refs = _Refs()
    refs.feed(page_path.read_text())
    for h in refs.hrefs:
        if not h.startswith("#"):
            assert (page_path.parent / h).resolve().is_file(), h


def test_cli_report_on_an_empty_results_folder(tmp_path, capsys):
    root = tmp_path / "results"
    root.mkdir()
    assert cli_main(["report", "--results", str(root)]) == 0
    out = capsys.readouterr().out
    assert all(f"{s.folder:<16} missing" in out for s in STUDIES)
    assert (root / "report.html").is_file()
    assert cli_main(["report", "--results", str(tmp_path / "nope")]) == 2


def test_stale_by_code_version_not_by_a_docs_only_commit(tmp_path):
    root = tmp_path / "results"
    _study(root / "frequency_ratio", "abc123")
    prov = json.loads((root / "frequency_ratio" / "provenance.json").read_text())
    prov["code_version"] = "0.1.0+aaaaaaaaaaaa"
    (root / "frequency_ratio" / "provenance.json").write_text(json.dumps(prov))
    # provenance.json changed after the manifest: refresh the manifest entry
    folder = root / "frequency_ratio"
    _io.write_manifest(folder, files=[p for p in folder.iterdir() if p.name != "manifest.json"])
    _study(root / "impact", "abc123")
    same = collect(root, current_commit="def456", current_version="0.1.0",
                   current_code="0.1.0+aaaaaaaaaaaa")
    other = collect(root, current_commit="abc123", current_version="0.1.0",
                    current_code="0.1.0+bbbbbbbbbbbb")
    fr_same = next(s for s in same.studies if s.info.folder == "frequency_ratio")
    fr_other = next(s for s in other.studies if s.info.folder == "frequency_ratio")
    assert not any("made by" in p for p in fr_same.problems)  # another commit, same code
    assert any("made by code" in p for p in fr_other.problems)
