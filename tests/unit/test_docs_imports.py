"""Every ``import`` line the README and docs/ show a user still imports: a module moved or
renamed without its documentation is caught here."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")),
         *sorted((ROOT / "cosim").glob("**/README.md")), ROOT / "blocks" / "README.md"]
IMPORT = re.compile(r"^\s*(from (cosim|blocks)[\w.]* import [\w, ]+|import (cosim|blocks)[\w.]*)"
                    r"\s*(#.*)?$")


def documented_imports() -> list[tuple[str, str]]:
    """(page:line, statement) of every import of cosim or blocks shown in the pages."""
    found = []
    for page in PAGES:
        for number, line in enumerate(page.read_text().splitlines(), start=1):
            match = IMPORT.match(line)
            if match:
                found.append((f"{page.relative_to(ROOT)}:{number}", match.group(1).strip()))
    return found


def test_the_pages_show_imports_at_all():
    assert len(documented_imports()) >= 10


@pytest.mark.parametrize("where, statement", documented_imports(),
                         ids=[w for w, _ in documented_imports()])
def test_documented_import_works(where, statement):
    exec(statement, {})
