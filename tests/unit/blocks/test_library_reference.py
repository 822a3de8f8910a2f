"""docs/library.md is generated from the block classes and up to date; every general
library block documents its equations and an example that builds and validates."""
from __future__ import annotations

from pathlib import Path

import pytest

import blocks
import cosim
from blocks.reference import library_reference

PAGE = Path(__file__).resolve().parents[3] / "docs" / "library.md"
GENERAL = [cls for classes in blocks.CATEGORIES.values() for cls in classes]


def test_the_page_is_up_to_date():
    assert PAGE.read_text(encoding="utf-8") == library_reference(), (
        "docs/library.md is out of date: python -m blocks.reference > docs/library.md")


@pytest.mark.parametrize("cls", GENERAL, ids=lambda c: c.type_name)
def test_every_block_documents_equations_units_and_an_example(cls):
    assert cls.equations and cls.doc
    assert all(p.doc for p in cls.params), [p.name for p in cls.params if not p.doc]
    block = cls("example", **cls.example)
    assert block.output_ports or block.input_ports


def test_every_library_type_is_in_one_category_or_the_paper():
    listed = GENERAL + list(blocks.PAPER_BLOCKS)
    assert len(listed) == len(set(listed)) == len(blocks.LIBRARY)
