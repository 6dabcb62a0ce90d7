"""docs/api-reference.md is what docs/gen_api_reference.py generates from the code today."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_committed_reference_matches_the_generator() -> None:
    spec = importlib.util.spec_from_file_location("gen_api_reference",
                                                  ROOT / "docs" / "gen_api_reference.py")
    assert spec is not None and spec.loader is not None
    generator = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(generator)
    committed = (ROOT / "docs" / "api-reference.md").read_text(encoding="utf-8")
    assert committed == generator.render(), (
        "docs/api-reference.md is out of date: run python docs/gen_api_reference.py")
