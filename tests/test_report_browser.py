"""The report page in a real headless browser (Debian's Chromium): at 1280 and 420 px
wide nothing overflows the window sideways (wide tables scroll inside their own box),
every embedded image and every full-size PNG it links to loads, and the screenshot
is a real page (not blank). Skipped only when no Chromium binary is installed
(``make test`` installs it when run as root)."""

import html
import json
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from pegvib_opt.cli import main as cli_main

from ._report_fixtures import impact_like

CHROMIUM = next((p for p in (shutil.which(n) for n in ("chromium", "chromium-browser",
                                                          "google-chrome")) if p), None)
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium binary installed")

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--disable-dev-shm-usage"]

# Headless Chromium will not make a window narrower than 500 px, so the page is laid
# out in an iframe of exactly the width under test (its own viewport: media queries,
# innerWidth and overflow are the frame's). After load, a script measures the page's
# width against the frame's, each embedded image, and each linked full-size PNG loaded
# as an image, and writes the result into the host's DOM.
HOST = """<!DOCTYPE html><html><head><meta charset="utf-8"><style>html,body{margin:0}
iframe{border:0;display:block}</style></head><body>
<iframe id="f" src="PAGE" style="width:WIDTHpx;height:HEIGHTpx"></iframe>
<script>
document.getElementById('f').addEventListener('load', async () => {
  const w = document.getElementById('f').contentWindow, d = w.document;
  const imgs = [...d.images];
  const links = [...new Set([...d.querySelectorAll('figure a[href$=".png"]')]
    .map(a => a.href))];
  const wrapped = imgs.filter(i => i.parentElement.tagName === 'A'
    && i.parentElement.href.endsWith('.png')).length;
  const loaded = await Promise.all(links.map(h => new Promise(ok => {
    const i = new Image(); i.onload = () => ok(i.naturalWidth > 0); i.onerror = () => ok(false);
    i.src = h; })));
  const wide = [...d.body.querySelectorAll('*')].filter(e => !e.closest('.scroll')
    && e.getBoundingClientRect().right > w.innerWidth + 1).map(e => e.tagName);
  const r = {scrollWidth: d.documentElement.scrollWidth, innerWidth: w.innerWidth,
    viewport: !!d.querySelector('meta[name=viewport]'),
    images: imgs.length, imagesOk: imgs.filter(i => i.complete && i.naturalWidth > 0).length,
    imgMaxRight: Math.max(0, ...imgs.map(i => i.getBoundingClientRect().right)),
    wrapped: wrapped, links: links.length, linksOk: loaded.filter(Boolean).length,
    wide: wide.slice(0, 8)};
  const p = document.createElement('pre'); p.id = 'probe';
  p.textContent = JSON.stringify(r); document.body.appendChild(p);
});
</script></body></html>"""


def _host(page: Path, width: int, height: int) -> Path:
    from urllib.parse import quote

    host = page.with_name(f"host-{width}.html")  # beside the page: same relative links
    host.write_text(HOST.replace("PAGE", quote(page.name)).replace("WIDTH", str(width))
                    .replace("HEIGHT", str(height)))
    return host


def _chromium(args, tmp: Path, timeout=90) -> str:
    with tempfile.TemporaryDirectory(dir=tmp) as profile:
        res = subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args],
                             capture_output=True, text=True, timeout=timeout)
    assert res.returncode == 0, res.stderr[-2000:]
    return res.stdout


def _probe(page: Path, width: int, tmp: Path) -> dict:
    host = _host(page, width, 900)
    dom = _chromium(["--window-size=1300,900", "--virtual-time-budget=15000",
                     "--allow-file-access-from-files", "--dump-dom", host.as_uri()], tmp)
    host.unlink()
    m = re.search(r'<pre id="probe">(.*?)</pre>', dom, re.S)
    assert m, f"probe did not run; DOM tail: {dom[-500:]}"
    return json.loads(html.unescape(m.group(1)))


def test_report_in_chromium_at_1280_and_420_px(tmp_path):
    root = tmp_path / "runs"
    impact_like(root / "out", rows=14)  # a reduced study written with --out out
    impact_like(root / "killed", manifest=False)
    assert cli_main(["report", str(root)]) == 0
    page = root / "report.html"
    assert page.is_file()
    for width in (1280, 420):
        r = _probe(page, width, tmp_path)
        assert r["innerWidth"] == width, r
        assert r["scrollWidth"] <= r["innerWidth"], r  # no horizontal overflow
        assert not r["wide"], r
        assert r["viewport"], r
        assert r["images"] == 2 and r["imagesOk"] == r["images"], r  # every image loaded
        assert r["imgMaxRight"] <= width, r
        assert r["wrapped"] == r["images"], r  # every figure is a link to its PNG
        assert r["links"] == 2 and r["linksOk"] == r["links"], r  # the PNGs load at full size
        shot = tmp_path / f"report_{width}.png"
        host = _host(page, width, 2400)
        _chromium([f"--window-size={max(width, 500)},2400", f"--screenshot={shot}",
                   "--allow-file-access-from-files", host.as_uri()], tmp_path)
        host.unlink()
        img = imread(shot)[:, :width]  # the frame; right of it (at 420 px) is empty
        assert img.shape[1] == width, img.shape
        assert float(np.std(img[..., :3])) > 0.05  # text and figures, not a blank page
