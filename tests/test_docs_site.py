"""The documentation build's own checks (docs/_ext/site_checks.py): a broken internal link fails
the build, and ``tcp://`` addresses are text, not links; .ci/run runs the README's commands."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from support.paths import ROOT

sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import site_checks  # noqa: E402


def write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")


def test_broken_links_finds_missing_files_and_anchors_only(tmp_path):
    write(tmp_path / "b.html", "<h1 id='ok'>b</h1><a name='old'></a>")
    write(tmp_path / "sub" / "c.html", "<a href='../b.html#ok'>up</a><img src='../_static/x.png'>")
    write(tmp_path / "_static" / "x.png", "")
    write(
        tmp_path / "a.html",
        "<a href='b.html#ok'>fine</a><a href='b.html#old'>fine</a><a href='#top' id='top'>fine</a>"
        "<a href='https://example.org/none.html'>external</a><a href='mailto:x@y'>mail</a>"
        "<a href='b.html#missing'>bad anchor</a><a href='nothing.html'>bad file</a>"
        "<a href='sub/'>a folder without index</a><img src='data:image/png;base64,AAAA'>",
    )
    assert site_checks.broken_links(tmp_path) == [
        "a.html: b.html#missing (no such anchor)",
        "a.html: nothing.html (no such file)",
        "a.html: sub/ (no such file)",
    ]


@pytest.fixture
def tiny_site(tmp_path):
    src = tmp_path / "src"
    write(
        src / "conf.py",
        f"import sys\nsys.path.insert(0, {str(ROOT / 'docs' / '_ext')!r})\n"
        "extensions = ['site_checks']\nproject = 'tiny'\n",
    )
    write(src / "index.rst", "Tiny\n====\n\n.. toctree::\n\n   other\n\nConnect to tcp://host:8786 now.\n")
    write(src / "other.rst", "Other\n=====\n\nBack to :doc:`index`.\n\n.. raw:: html\n\n   LINK\n")
    return src


def build(src, out):
    return subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", str(src), str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_the_docs_build_fails_on_a_broken_internal_link(tiny_site, tmp_path):
    other = tiny_site / "other.rst"
    other.write_text(other.read_text().replace("LINK", "<a href='index.html'>home</a>"))
    good = build(tiny_site, tmp_path / "good")
    assert good.returncode == 0, good.stderr
    page = (tmp_path / "good" / "index.html").read_text()
    assert "tcp://host:8786" in page and 'href="tcp://' not in page  # text, not a link
    other.write_text(other.read_text().replace("index.html'", "index.html#no-such-section'"))
    bad = build(tiny_site, tmp_path / "bad")
    assert bad.returncode != 0
    assert "broken internal link: other.html: index.html#no-such-section (no such anchor)" in bad.stderr


def test_ci_runs_the_readmes_test_and_docs_commands_verbatim():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    commands = re.findall(r"```bash\n(.*?)\n```", readme, re.S)
    test_cmd = next(c for c in commands if "pytest" in c)
    docs_cmd = next(c for c in commands if "sphinx-build" in c)
    assert test_cmd in ci and docs_cmd in ci
    assert ci.index(test_cmd) < ci.index(docs_cmd)


def test_an_empty_page_is_seen_as_empty_in_a_browser(tmp_path):
    """The browser look (where CI's chromium-headless-shell is installed) tells a page with
    content from an empty one."""
    sys.path.insert(0, str(ROOT / "docs" / "_ext"))
    import examples

    if examples.browser() is None:
        pytest.skip("no headless Chromium (CI installs chromium-headless-shell)")
    write(tmp_path / "empty.html", "<html><body></body></html>")
    text = "".join(
        f"<p>line {i} of a page with content, long enough to fill the column</p>" for i in range(60)
    )
    write(tmp_path / "full.html", f"<html><body style='margin-left:35%'>{text}</body></html>")
    seen = dict(site_checks.look_at_pages(tmp_path, tmp_path / "shots", ["empty", "full"]))
    assert seen == {"empty": True, "full": False}
    assert (tmp_path / "shots" / "full.png").exists()
