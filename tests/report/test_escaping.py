"""Every HTML page escapes what it shows: a scene's name or description holding ``<``, ``&``
or ``<script>`` appears as text, never as markup (issue 18: ``select_autoescape(["html"])``
never matched the ``*.html.j2`` templates, so it was written raw)."""

from __future__ import annotations

import pytest

from lammpsgran.jinja import environment, template_dir

NAME = "a<b & <script>alert(1)</script>"
DESCRIPTION = "x < y & <script>evil()</script> <b>bold</b>"


@pytest.mark.parametrize("template", sorted(p.name for p in template_dir().glob("*.html.j2")))
def test_every_page_template_autoescapes(template):
    """The three pages (report, sweep, Couette study) all load through the one page
    environment, and it escapes each of them."""
    env = environment(html=True)
    auto = env.autoescape(template) if callable(env.autoescape) else env.autoescape
    assert auto is True, template
    src = "{{ v }}"
    assert env.from_string(src).render(v="<i>&") == "&lt;i&gt;&amp;"


def test_decks_are_not_escaped():
    """A LAMMPS deck is text: ``&`` (LAMMPS's line continuation) and ``<`` stay as they are."""
    env = environment(html=False)
    assert env.from_string("{{ v }}").render(v="a & b < c") == "a & b < c"


@pytest.mark.lammps
def test_a_report_shows_markup_in_a_scene_name_and_description_as_text(tmp_path):
    import lammpsgran
    from lammpsgran.report.run_report import write_report
    d = tmp_path / "run"
    m = lammpsgran.run("two-disk", d, progress=False,
                       overrides=[f"name={NAME}", f"description={DESCRIPTION}",
                                  "run.steps=200"])
    assert m.status == "ok"
    html = write_report([d]).read_text()
    assert "<script>" not in html and "<b>bold" not in html
    assert "a&lt;b &amp; &lt;script&gt;alert(1)&lt;/script&gt;" in html      # the name
    assert "x &lt; y &amp; &lt;script&gt;evil()&lt;/script&gt;" in html       # the description
    assert "<title>lammpsgran report: a&lt;b &amp;" in html
