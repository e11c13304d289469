"""The documentation site: every public name has an API entry, every nav page exists.

The site itself is built (strictly, every example executed) by ``make docs``, which
``make test`` runs; these checks are the fast part that needs no build.
"""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"

#: Public modules whose ``__all__`` the API reference documents.
MODULES = (
    "chainedform",
    "chainedform.interop",
    "chainedform.tracking",
    "chainedform.vehicles",
    "chainedform.compare",
)


def _api_entries() -> set[str]:
    entries: set[str] = set()
    for page in (DOCS / "api").glob("*.md"):
        entries.update(re.findall(r"^::: ([\w.]+)\s*$", page.read_text(), flags=re.MULTILINE))
    return entries


def _resolve(entry: str) -> object:
    module_name, _, attr = entry.rpartition(".")
    return getattr(importlib.import_module(module_name), attr)


@pytest.mark.parametrize("module", MODULES)
def test_every_public_name_has_an_api_entry(module: str) -> None:
    # A name is documented when an entry of the same name shows the same object (re-exports
    # such as chainedform.Hovercraft are documented once, under chainedform.vehicles).
    entries = _api_entries()
    mod = importlib.import_module(module)
    missing = []
    for name in mod.__all__:
        if name == "__version__":
            continue
        obj = getattr(mod, name)
        same = [e for e in entries if e.rpartition(".")[2] == name and _resolve(e) is obj]
        if not same:
            missing.append(name)
    assert missing == [], f"{module}: no '::: NAME' entry in docs/api for {missing}"


def test_api_entries_name_real_objects() -> None:
    for entry in sorted(_api_entries()):
        module_name, _, attr = entry.rpartition(".")
        assert hasattr(importlib.import_module(module_name), attr), entry


def test_nav_pages_exist_and_every_page_is_in_the_nav() -> None:
    config = (ROOT / "mkdocs.yml").read_text()
    nav = set(re.findall(r":\s*([\w/]+\.md)\s*$", config, flags=re.MULTILINE))
    missing = sorted(p for p in nav if not (DOCS / p).is_file())
    assert missing == [], f"mkdocs.yml lists pages that do not exist: {missing}"
    pages = {str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md") if "snippets" not in p.parts}
    assert sorted(pages - nav) == [], "pages missing from the nav of mkdocs.yml"


def test_docs_speak_to_users() -> None:
    # No page cites files or processes a user of the package cannot see.
    for page in DOCS.rglob("*.md"):
        text = page.read_text()
        assert "MATH.md" not in text, page
        assert not re.search(r"\bissue \d+\b", text, flags=re.IGNORECASE), page
