"""The diagnose report (index.html) in a real browser, headless Chromium (tools/test.sh installs it):
the verdict comes first, nothing runs off a 1000 px wide page, every figure loads, the candidate
table names units and intervals. The screenshot is kept in tests/artifacts/diagnose_report.png."""
import json
import re
from pathlib import Path

import numpy as np
import pytest

from fwmav_swarm.diagnose import report, synth
from fwmav_swarm.diagnose.measured import COLUMNS
from fwmav_swarm.diagnose.trial import run_trial
from fwmav_swarm.viz import browser

ARTIFACTS = Path(__file__).resolve().parent / "artifacts"
EXE = browser.find_chromium()
pytestmark = pytest.mark.skipif(EXE is None, reason="no chromium on PATH (Debian: apt-get install chromium; "
                                                    "tools/test.sh installs it when run as root)")

PROBE = """<script>window.addEventListener('load', () => {
  const r = s => { const e = document.querySelector(s); return e ? e.getBoundingClientRect().top + scrollY : -1; };
  const imgs = [...document.images].map(i => [i.getAttribute('src'), i.complete && i.naturalWidth > 0]);
  const out = {scroll_width: document.documentElement.scrollWidth, client_width: document.documentElement.clientWidth,
               verdict_top: r('.verdict'), first_table_top: r('table'), first_figure_top: r('figure'),
               details_top: r('details'), images: imgs, h2: [...document.querySelectorAll('h2')].map(h => h.textContent)};
  const p = document.createElement('pre'); p.id = 'fwmav-probe'; p.textContent = JSON.stringify(out);
  document.body.appendChild(p);
});</script>"""


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    d = tmp_path_factory.mktemp("diagnose_report")
    sen = synth.parse_sensor("proof_mass", delay=0.004, gain=["current_left=1.03"], offset=["theta_left=0.01"])
    tr = run_trial("spring_deflection_limit", noise=0.02, seed=3, sensor=sen)
    html = report.write_report(tr.result, d, "synthetic proof-mass record")
    src = html.read_text()
    i = src.rfind("</body>")
    probe_html = d / "probe.html"
    probe_html.write_text(src[:i] + PROBE + src[i:])
    r = browser._run(EXE, ["--window-size=1000,800", "--virtual-time-budget=5000", "--dump-dom",
                           probe_html.resolve().as_uri()], 180.0)
    m = re.search(r'<pre id="fwmav-probe">(.*?)</pre>', r.stdout, re.S)
    assert m, r.stderr[-2000:]
    import html as h
    facts = json.loads(h.unescape(m.group(1)))
    ARTIFACTS.mkdir(exist_ok=True)
    shot = browser.screenshot(EXE, html, ARTIFACTS / "diagnose_report.png", 1000, 1400)
    return tr, src, facts, shot


def test_verdict_first_and_nothing_runs_off_the_page(page):
    tr, src, facts, shot = page
    assert tr.named == ["spring_deflection_limit"], tr.result.verdict
    assert facts["scroll_width"] <= facts["client_width"], facts          # long lines wrap
    assert 0 <= facts["verdict_top"] < facts["first_table_top"] < facts["first_figure_top"] < facts["details_top"]
    assert facts["h2"][:2] == ["Candidates", "Sensor nuisances (fitted before any physics is named)"]
    assert facts["images"] and all(ok for _, ok in facts["images"]), facts["images"]
    from PIL import Image
    im = np.asarray(Image.open(shot).convert("RGB")).astype(float)
    assert im.shape == (1400, 1000, 3) and im.std() > 10


def test_units_and_intervals_in_the_report(page):
    tr, src, _, _ = page
    n = tr.result.named[0]
    lo, hi = n["ci"]["theta_limit"]
    # the named effect in the verdict with its unit and interval, and in the candidate table
    assert f"theta_limit = {n['params']['theta_limit']:.4g} rad [{lo:.4g}, {hi:.4g}]" in src
    assert "<td>4.00 ms</td>" in src or "<b>4.00 ms</b>" in src
    for c in tr.result.channels:
        assert f"<td class='l'>{c}</td><td class='l'>{COLUMNS[c][0].replace('*', ' ')}</td>" in src
