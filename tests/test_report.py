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
from pegvib_opt.runs.report import STUDIES, VERDICT_ORDER, collect, render_html, write_report
from pegvib_opt.schemas import study_defaults

from ._report_fixtures import impact_like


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
    assert fr_other.status == "stale"
    assert any(p.startswith("code version") and "0.1.0+aaaaaaaaaaaa" in p and
               "0.1.0+bbbbbbbbbbbb" in p for p in fr_other.problems)


class _Tags(HTMLParser):
    """Every start tag with its attributes, and the images inside links."""

    def __init__(self):
        super().__init__()
        self.stack, self.linked_imgs, self.imgs, self.metas = [], [], 0, []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "a":
            self.stack.append(a.get("href"))
        if tag == "img":
            self.imgs += 1
            if self.stack:
                self.linked_imgs.append(self.stack[-1])
        if tag == "meta":
            self.metas.append(a)

    def handle_endtag(self, tag):
        if tag == "a" and self.stack:
            self.stack.pop()


def test_a_study_written_with_out_out_is_found_ok_and_the_page_goes_beside_it(
        tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    impact_like(tmp_path / "out")
    assert cli_main(["report", "out"]) == 0
    printed = capsys.readouterr().out
    assert printed.splitlines()[0].split()[:3] == ["impact", "ok", "out"]
    page = tmp_path / "out.html"
    assert page.is_file() and not (tmp_path / "out" / "report.html").exists()
    assert _io.verify(tmp_path / "out") == []  # nothing was written inside the study
    text = page.read_text()
    tags = _Tags()
    tags.feed(text)
    assert {"name": "viewport", "content": "width=device-width, initial-scale=1"} in tags.metas
    # every figure is a link to its own PNG (full size), relative to the page
    assert tags.imgs == 2 and len(tags.linked_imgs) == 2
    for h in tags.linked_imgs:
        assert h.endswith(".png") and (page.parent / h).is_file(), h
    # the overrides of the run and a link to its effective configuration
    assert "--set grid.n=9" in text
    refs = _Refs()
    refs.feed(text)
    assert "out/effective_config.toml" in refs.hrefs
    # a parent folder: the study is found below it, the page goes into the parent
    assert cli_main(["report", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert any(line.split()[:2] == ["impact", "ok"] for line in printed.splitlines())
    assert (tmp_path / "report.html").is_file()
    assert "make " not in (tmp_path / "report.html").read_text()


def test_killed_runs_are_incomplete_with_what_is_missing(tmp_path):
    root = tmp_path / "runs"
    impact_like(root / "a" / "killed", manifest=False)
    only_cfg = root / "b" / "only_config"
    impact_like(only_cfg, manifest=False)
    for name in ("provenance.json", "claims.csv", "fig2_09_Pn.png", "fig2_10_gamma.png"):
        (only_cfg / name).unlink()
    rep = collect(root, defaults=study_defaults)
    by = {s.folder.name: s for s in rep.studies if s.folder.parent != root}
    assert by["killed"].status == "incomplete" and by["only_config"].status == "incomplete"
    assert any("no manifest.json" in p for p in by["killed"].problems)
    prob = "; ".join(by["only_config"].problems)
    assert "no manifest.json" in prob and "provenance.json not written" in prob
    assert "claims.csv not written" in prob and "fig2_09_Pn.png" in prob
    # both are the chapter-2 study (from the provenance / the config header), not missing
    assert by["only_config"].info.folder == "impact"
    assert by["only_config"].rebuild == (
        f"pegvib-opt study-impact --config {only_cfg.as_posix()}/effective_config.toml "
        f"--out {only_cfg.as_posix()}")
    page = render_html(rep, base=tmp_path)
    assert "[incomplete]" in page and "--set grid.n=9" in page and "make " not in page


def test_refuses_to_write_inside_a_study_folder(tmp_path, capsys):
    study = impact_like(tmp_path / "out")
    (study.parent / "killed").mkdir()
    (study.parent / "killed" / "effective_config.toml").write_text("# killed\n")
    for out in (study / "r.html", study / "sub" / "r.html", study.parent / "killed" / "r.html"):
        assert cli_main(["report", str(study), "--out", str(out)]) == 2
        assert "--out must not be inside a study folder" in capsys.readouterr().err
        assert not out.exists()
    assert _io.verify(study) == []
    import pytest

    from pegvib_opt.errors import ParameterError
    with pytest.raises(ParameterError, match="inside a study folder"):
        write_report(study, study / "x.html")


def test_verdicts_are_ordered_by_meaning(tmp_path):
    impact_like(tmp_path / "out", rows=12)
    rep = collect(tmp_path / "out")
    s = rep.studies[0]
    page = render_html(rep, base=tmp_path)
    line = page.split("<b>Verdicts:</b> ", 1)[1].split("</p>", 1)[0]
    words = [w.split(" ")[0] for w in line.split(", ")]
    assert sorted(words) == sorted(s.verdicts)
    assert words == sorted(words, key=VERDICT_ORDER.index)
    assert words[:2] == ["reproduced", "holds"] and words.index("contradicted") < \
        words.index("input")


def test_a_stale_study_says_what_changed(tmp_path):
    impact_like(tmp_path / "out", version="0.0.9", commit="0ld0ld0ld0ld9", code="0.0.9+aaaa")

    def defaults(study):  # the packaged defaults, one changed since the run
        d = study_defaults(study)
        d["nominal"]["e"] = 0.35
        return d

    rep = collect(tmp_path / "out", current_commit="fe3fe3fe3fe3", current_version="0.1.0",
                  current_code="0.1.0+bbbb", defaults=defaults)
    s = rep.studies[0]
    assert s.status == "stale"
    text = "; ".join(s.problems)
    assert "package version: made by 0.0.9, current is 0.1.0" in text
    assert "git commit: made at 0ld0ld0ld0ld, current is fe3fe3fe3fe3" in text
    assert "nominal.e" in text and "grid.n (--set)" in text
    assert any(d.startswith("nominal.e: 0.3 -> 0.35") for d in s.config_diff)
    assert any(d.startswith("grid.n: 9 -> 41") and d.endswith("(--set)") for d in s.config_diff)
    page = render_html(rep, base=tmp_path)
    assert "What changed" in page and "nominal.e: 0.3 -&gt; 0.35" in page
    out = tmp_path / "out"
    assert (f"pegvib-opt study-impact --config {out.as_posix()}/effective_config.toml "
            f"--out {out.as_posix()}") in page
