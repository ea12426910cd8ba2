"""docs/plugins.md shows a complete third-party package; tests/test_cli_thirdparty.py installs
and runs one. They are the same package: each file the page shows is the file the test writes."""

from __future__ import annotations

import re
import textwrap
from pathlib import Path

from thirdparty.make import HELLO, HELLO_DATA, write_package

PAGE = Path(__file__).resolve().parents[1] / "docs" / "plugins.md"


def shown_files() -> dict[str, str]:
    """Each "`path`:" line of the page followed by a fenced block: path -> the block's text."""
    found = re.findall(r"^`([^`\n]+)`:\n\n```[a-z]*\n(.*?)^```", PAGE.read_text(), flags=re.M | re.S)
    return {path: text for path, text in found}


def test_the_page_shows_the_package_the_third_party_test_installs(tmp_path):
    shown = shown_files()
    assert shown["aa_hello/__init__.py"].strip() == textwrap.dedent(HELLO).strip()
    for rel, text in HELLO_DATA.items():
        assert shown[f"aa_hello/{rel}"].strip() == textwrap.dedent(text).strip(), rel
    # and the page's pyproject ships those files as package data, as the test's does
    written = (write_package(tmp_path, "aa-hello", "hello", "aa_hello", HELLO, HELLO_DATA) / "pyproject.toml").read_text()
    [line] = [x for x in written.splitlines() if x.startswith("package-data")]
    assert line in shown["pyproject.toml"].splitlines()
