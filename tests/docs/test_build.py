"""The documentation site builds as ``make docs`` builds it -- warnings as errors, every
cross-reference resolved (``-W -n``) -- into a temporary directory, and the result works
offline: no remote script, stylesheet, font or math loader, and search has its index
(``searchindex.js``, loaded by a ``<script>`` tag, so it works from ``file://``).  A broken
``:func:`` fails the build."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

# one build per session: every test of this module on one xdist worker (make test: loadgroup)
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("docs-build")]

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
REMOTE = re.compile(r"""<(?:script|link|img|iframe)\b[^>]*(?:src|href)=["'](?:https?:)?//""")


def sphinx(src: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going",
                           "-n", "-q", "-d", str(out / ".doctrees"), *extra, str(src),
                           str(out)], capture_output=True, text=True, timeout=900, cwd=ROOT)


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    pytest.importorskip("sphinx", reason="the docs extra is not installed (make install has it)")
    out = tmp_path_factory.mktemp("html")
    done = sphinx(DOCS, out)
    assert done.returncode == 0, done.stderr[-6000:]
    return out


def test_the_site_builds_without_a_warning(site):
    for page in ("index.html", "reference/api.html", "reference/cli.html",
                 "tutorials/first-run.html", "evidence/tables.html", "gallery/index.html",
                 "search.html"):
        assert (site / page).is_file(), page
    # the API reference recursed the package
    assert (site / "reference/api/generated/lammpsgran.rundir.reader.html").is_file()


def test_nothing_is_loaded_from_the_network(site):
    bad = {}
    for page in site.rglob("*.html"):
        hits = REMOTE.findall(page.read_text(errors="replace"))
        if hits:
            bad[str(page.relative_to(site))] = hits[:3]
    assert not bad, bad
    for css in site.rglob("*.css"):
        assert not re.search(r"@import\s+url\(\s*['\"]?https?:|url\(\s*['\"]?https?://",
                             css.read_text(errors="replace")), css
    assert "mathjax" not in (site / "index.html").read_text().lower()


def test_search_finds_resume(site):
    index = (site / "searchindex.js").read_text()
    assert index.startswith("Search.setIndex(")      # a script, so it loads from file://
    assert '"resum' in index                        # the stemmed term "resume"
    assert "searchindex.js" in (site / "search.html").read_text()


def test_every_figure_is_there(site):
    missing = []
    for page in site.rglob("*.html"):
        for src in re.findall(r'<img[^>]+src="([^"]+)"', page.read_text(errors="replace")):
            if not (page.parent / src).resolve().is_file():
                missing.append((str(page.relative_to(site)), src))
    assert not missing, missing[:10]


def test_a_broken_cross_reference_fails_the_build(tmp_path):
    pytest.importorskip("sphinx")
    src = tmp_path / "src"
    src.mkdir()
    # the site's configuration and extension, one page with a reference to nothing
    (src / "conf.py").write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(DOCS / '_ext')!r})\n"
        f"__file__ = {str(DOCS / 'conf.py')!r}\n"
        f"exec(compile(open(__file__).read(), __file__, 'exec'))\n"
        "templates_path = []\nhtml_static_path = []\nhtml_css_files = []\n")
    (src / "index.md").write_text("# Broken\n\n{func}`lammpsgran.no_such_function` and "
                                  "{func}`lammpsgran.open_run`\n\n```{eval-rst}\n"
                                  ".. autofunction:: lammpsgran.open_run\n```\n")
    done = sphinx(src, tmp_path / "out")
    assert done.returncode != 0
    assert "lammpsgran.no_such_function" in done.stderr
    assert "reference target not found: lammpsgran.no_such_function" in done.stderr
    assert "reference target not found: lammpsgran.open_run " not in done.stderr
