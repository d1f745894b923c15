"""The docs work offline and are readable (issue 26, item 2): a page with formulas, built with
the project's docs settings (``docs/_offline.py``) and opened by headless Chromium with every host
name unresolvable, shows typeset math (MathJax's ``mjx-container`` elements, no raw ``\\[ … \\]``
left); the scenario reference's tables wrap at 1400 px instead of running past the page.

The build is small (the formula page, the scenario reference and an index; the real
``docs/conf.py`` extensions, MyST extensions and theme read from it with ``ast``), so the test
runs in seconds; ``tests/test_docs.py`` builds the whole site."""

from __future__ import annotations

import ast
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _conf_literals(names):
    tree = ast.parse((DOCS / "conf.py").read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            t = node.targets[0]
            if isinstance(t, ast.Name) and t.id in names:
                out[t.id] = ast.literal_eval(node.value)
    return out


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("offline_docs")
    src = tmp / "src"
    src.mkdir()
    shutil.copytree(DOCS / "_static", src / "_static")
    for page in ("mathematics.md", "scenario_reference.md"):
        shutil.copyfile(DOCS / page, src / page)
    (src / "index.md").write_text("# test\n\n```{toctree}\nmathematics\nscenario_reference\n```\n")
    lit = _conf_literals({"extensions", "myst_enable_extensions", "html_theme"})
    conf = [
        "import sys",
        f"sys.path.insert(0, {str(DOCS)!r})",
        "from _offline import *  # noqa",
        f"extensions = {[e for e in lit['extensions'] if e != 'sphinx.ext.autodoc']!r}",
        f"myst_enable_extensions = {lit['myst_enable_extensions']!r}",
        f"html_theme = {lit['html_theme']!r}",
        "exclude_patterns = ['_build', *exclude_static]",
        "nb_execution_mode = 'off'",
        "suppress_warnings = ['myst.header', 'myst.xref_missing', 'toc.not_included']",
    ]
    (src / "conf.py").write_text("\n".join(conf) + "\n")
    html = tmp / "html"
    proc = subprocess.run(
        [sys.executable, "-m", "sphinx", "-q", "-b", "html", str(src), str(html)],
        capture_output=True,
        text=True,
        timeout=300,
        env=dict(os.environ, MPLBACKEND="Agg"),
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return html


def _chromium_dom(page: Path, tmp_path: Path) -> str:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("chromium is not installed (Debian package `chromium`; scripts/system_deps.sh)")
    cmd = [
        exe,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--host-resolver-rules=MAP * ~NOTFOUND",  # offline: no CDN can be reached
        "--allow-file-access-from-files",
        f"--user-data-dir={tmp_path / 'profile'}",
        "--window-size=1400,900",
        "--virtual-time-budget=20000",
        "--dump-dom",
        page.as_uri(),
    ]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)
    except subprocess.TimeoutExpired:
        pytest.skip("chromium did not finish within 120 s")
    if "<html" not in proc.stdout:
        pytest.skip(f"chromium dumped no DOM here: {proc.stderr[-300:]}")
    return proc.stdout


def _strip_scripts(dom: str) -> str:
    return re.sub(r"<script\b.*?</script>", "", dom, flags=re.S | re.I)


def test_docs_settings_serve_mathjax_locally():
    from importlib.util import module_from_spec, spec_from_file_location

    spec = spec_from_file_location("_offline", DOCS / "_offline.py")
    mod = module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert not re.match(r"^(https?:)?//", mod.mathjax_path)
    assert (DOCS / "_static" / mod.mathjax_path).is_file()
    assert (DOCS / "_static" / "mathjax" / "LICENSE").read_text().lstrip().startswith("Apache")
    assert "from _offline import" in (DOCS / "conf.py").read_text()


def test_formulas_render_offline(site, tmp_path):
    page = site / "mathematics.html"
    text = page.read_text()
    assert "cdn.jsdelivr" not in text and "mathjax/tex-chtml.js" in text
    raw = text.count('class="math notranslate')
    assert raw > 10  # the page has formulas to render
    dom = _strip_scripts(_chromium_dom(page, tmp_path))
    rendered = dom.count("<mjx-container")
    assert rendered >= raw, (rendered, raw)
    body = re.sub(r"<[^>]+>", " ", dom)
    assert "\\[" not in body and "\\(" not in body, "raw TeX left on the page"


def test_scenario_reference_tables_wrap(site, tmp_path):
    page = site / "scenario_reference.html"
    probe = """<script>
window.addEventListener('load', () => setTimeout(() => {
  const art = document.querySelector('article') || document.body;
  const a = art.getBoundingClientRect();
  const out = [];
  for (const t of art.querySelectorAll('table')) {
    const r = t.getBoundingClientRect();
    const w = t.parentElement;
    const wr = w.getBoundingClientRect();
    out.push({right: r.right, box: Math.min(a.right, wr.right), scroll: w.scrollWidth,
              client: w.clientWidth, window: window.innerWidth});
  }
  document.body.setAttribute('data-tables', JSON.stringify(out));
}, 200));
</script></body>"""
    probed = page.with_name("probe.html")
    probed.write_text(page.read_text().replace("</body>", probe))
    dom = _chromium_dom(probed, tmp_path)
    m = re.search(r"data-tables=\"([^\"]*)\"", dom)
    assert m, "the probe did not run"
    tables = json.loads(m.group(1).replace("&quot;", '"'))
    assert tables
    for t in tables:
        assert t["window"] == 1400
        # furo wraps a table in a box that scrolls sideways: a table wider than the box has its
        # right part (the "meaning" column) cut off; 756 px in 742 before tables.css
        assert t["scroll"] <= t["client"] + 1, t
