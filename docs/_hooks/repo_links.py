"""MkDocs hook: links in files included from the repository root (``--8<-- "RESULTS.md"``) made to work in the site.

RESULTS.md and CHANGELOG.md are written for GitHub, so their links are relative to the repository root
(``docs/figures/x.png``, ``configs/default.yaml``, ``README.md``). Included into ``docs/results.md`` by
pymdownx.snippets they would point nowhere. A Markdown preprocessor that runs right after the snippets rewrites,
on pages that include a snippet only:

* ``docs/...`` -> the same file inside the site (relative to the page);
* ``README.md`` / ``RESULTS.md`` / ``CHANGELOG.md`` -> the site's home, results and changelog pages;
* any other existing file of the repository -> its page on ``repo_url`` when mkdocs.yml sets one, else the
  link text alone (the path stays readable, nothing is left dangling);
* GitHub's list rules (a list right after a paragraph line, nested items indented by 2 spaces) -> the blank
  line and the 4-space indentation that Python-Markdown needs.
"""

from __future__ import annotations

import posixpath
import re
from pathlib import Path

from markdown import Extension
from markdown.preprocessors import Preprocessor

LINK = re.compile(r"(!?)\[([^\]\n]*)\]\(([^)\s]+)(\s+\"[^\"]*\")?\)")
PAGES = {"README.md": "index.md", "RESULTS.md": "results.md", "CHANGELOG.md": "changelog.md"}
_state: dict = {"page": None, "root": None, "docs": None, "repo_url": None}


ITEM = re.compile(r"^(\s*)([-*+]|\d+\.)\s")
FENCE = re.compile(r"^\s*(```|~~~)")


class _Rewrite(Preprocessor):
    def run(self, lines: list[str]) -> list[str]:
        page = _state["page"]
        if page is None:
            return lines
        depth = posixpath.dirname(page).count("/") + (1 if posixpath.dirname(page) else 0)
        up = "../" * depth
        return _lists([LINK.sub(lambda m: _link(m, up), line) for line in lines])


def _lists(lines: list[str]) -> list[str]:
    """GitHub's list rules in Python-Markdown's terms: a list may follow a paragraph line directly (a blank line is
    inserted before it), and nested items are indented by 2 spaces (doubled to the 4 Python-Markdown needs)."""
    out: list[str] = []
    in_fence = in_list = False
    for line in lines:
        if FENCE.match(line):
            in_fence = not in_fence
        if in_fence:
            out.append(line)
            continue
        item = ITEM.match(line)
        if not line.strip():
            out.append(line)
            continue
        if item and not item.group(1):
            if out and out[-1].strip() and not in_list:
                out.append("")
            in_list = True
        elif in_list and line.startswith(" "):
            indent = len(line) - len(line.lstrip(" "))
            line = " " * (2 * indent) + line.lstrip(" ")
        elif in_list and not line.startswith(" ") and out and not out[-1].strip():
            in_list = False
        out.append(line)
    return out


def _link(m: re.Match, up: str) -> str:
    bang, text, target, title = m.group(1), m.group(2), m.group(3), m.group(4) or ""
    if re.match(r"^[a-z][a-z0-9+.-]*:|^#|^/", target):
        return m.group(0)
    path, _, anchor = target.partition("#")
    anchor = f"#{anchor}" if anchor else ""
    if path in PAGES:
        return f"{bang}[{text}]({up}{PAGES[path]}{anchor}{title})"
    if path.startswith("docs/"):
        return f"{bang}[{text}]({up}{path[len('docs/'):]}{anchor}{title})"
    if not (_state["root"] / path).exists():
        return m.group(0)  # not a repository path: leave it to MkDocs' own checks
    if _state["repo_url"]:
        return f"{bang}[{text}]({_state['repo_url'].rstrip('/')}/blob/main/{path}{anchor}{title})"
    return text if not bang else f"`{path}`"


class _Extension(Extension):
    def extendMarkdown(self, md):  # noqa: N802 -- Python-Markdown's name
        md.preprocessors.register(_Rewrite(md), "quadjax_repo_links", 31)  # snippets run at 32


def on_config(config, **kwargs):
    _state["root"] = Path(config["config_file_path"]).resolve().parent
    _state["docs"] = Path(config["docs_dir"]).resolve()
    _state["repo_url"] = config.get("repo_url")
    config["markdown_extensions"].append(_Extension())
    return config


def on_page_markdown(markdown, page, **kwargs):
    _state["page"] = page.file.src_uri if "--8<--" in markdown else None
    return markdown
