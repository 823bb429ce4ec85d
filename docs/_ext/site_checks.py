"""Checks of the built site that Sphinx does not make, as a Sphinx extension (``docs/conf.py``).

* **Internal links**: every relative ``href`` and ``src`` of every built HTML page must name a
  file of the site, and its ``#anchor`` an ``id`` of that page. A broken one is a warning, so the
  build (``-W``) fails. External links are not followed: CI reaches no web site.
* **Pages in a browser**: where a headless Chromium is installed (CI installs
  ``chromium-headless-shell``), the main pages are screenshot into ``build/docs-screenshots/``; a
  screenshot without content (an empty or failed page) is a warning.
* **No links to non-web addresses**: docutils turns any ``scheme://...`` in a text into a link,
  such as the ``tcp://host:8786`` of ``--scheduler``'s help; those become plain literal text.
"""

from __future__ import annotations

import os
import posixpath
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

WEB = ("http", "https", "mailto", "ftp", "data", "javascript")


class _Page(HTMLParser):
    """The ids and the relative links of one HTML page."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.ids: set[str] = set()
        self.links: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("id", "name"):
            if a.get(key) and (key == "id" or tag == "a"):
                self.ids.add(a[key])
        for key in ("href", "src"):
            if a.get(key):
                self.links.append(a[key])


def broken_links(site: str | os.PathLike) -> list[str]:
    """Every relative link of the HTML pages under `site` that names a missing file or anchor,
    as ``"page.html: link"``."""
    site = Path(site)
    pages: dict[str, _Page] = {}
    for path in site.rglob("*.html"):
        page = _Page()
        page.feed(path.read_text(encoding="utf-8", errors="replace"))
        pages[path.relative_to(site).as_posix()] = page
    problems = []
    for name, page in sorted(pages.items()):
        for link in page.links:
            parts = urlsplit(link)
            if parts.scheme or parts.netloc or link.startswith("//"):
                continue  # another site (or data:): not checked here
            target = (
                name
                if not parts.path
                else posixpath.normpath(posixpath.join(posixpath.dirname(name), unquote(parts.path)))
            )
            if target.startswith("../"):
                problems.append(f"{name}: {link} (outside the site)")
                continue
            if (site / target).is_dir():
                target = posixpath.join(target, "index.html")
            if not (site / target).exists():
                problems.append(f"{name}: {link} (no such file)")
            elif parts.fragment and target in pages and unquote(parts.fragment) not in pages[target].ids:
                problems.append(f"{name}: {link} (no such anchor)")
    return problems


def _check_site(app, exception) -> None:
    if exception is not None or app.builder.format != "html":
        return
    from sphinx.util import logging

    log = logging.getLogger(__name__)
    for problem in broken_links(app.outdir):
        log.warning(f"broken internal link: {problem}", type="site_checks", subtype="link")
    pages, shots = app.config.site_check_pages, app.config.site_check_screenshots
    if not (pages and shots):
        return
    seen = look_at_pages(app.outdir, Path(shots), pages)
    for page, blank in seen:
        if blank:
            log.warning(f"{page}: its screenshot shows an empty page", type="site_checks", subtype="page")
    if seen:
        log.info(f"site_checks: screenshots of {len(seen)} pages in {shots}")


def look_at_pages(site, shots: Path, pages) -> list[tuple[str, bool]]:
    """Screenshot each page of `pages` (docnames) into `shots`; [(page, looks empty)], [] when
    no headless browser is installed."""
    import numpy as np
    import OpenImageIO as oiio
    from examples import browser, screenshot

    if browser() is None:
        return []
    shots.mkdir(parents=True, exist_ok=True)
    seen = []
    for name in pages:
        png = shots / f"{name.replace('/', '_')}.png"
        html = Path(site) / f"{name}.html"
        if not screenshot(html, png, size=(1280, 1400)):
            seen.append((name, True))
            continue
        px = oiio.ImageBuf(str(png)).get_pixels(oiio.FLOAT)[..., :3]
        w = px.shape[1]
        content = px[:, int(0.3 * w) : int(0.9 * w)]  # furo's article column, not its sidebars
        background = np.median(content.reshape(-1, 3), axis=0)
        ink = (np.abs(content - background).max(axis=2) > 0.15).any(axis=1)
        seen.append((name, float(ink.mean()) < 0.15))  # a page with content has ink on many rows
    return seen


def _unlink_non_web(app, doctree, docname) -> None:
    """``tcp://host:8786`` and the like as literal text, not as links nobody can follow."""
    from docutils import nodes

    for ref in list(doctree.findall(nodes.reference)):
        uri = ref.get("refuri", "")
        scheme = urlsplit(uri).scheme
        if scheme and scheme not in WEB and ref.astext() == uri:
            ref.replace_self(nodes.literal(uri, uri))


def setup(app):
    app.add_config_value("site_check_pages", [], "env", types=(list, tuple))  # docnames to look at
    app.add_config_value("site_check_screenshots", "", "env", types=(str,))  # where their screenshots go
    app.connect("doctree-resolved", _unlink_non_web)
    app.connect("build-finished", _check_site)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
