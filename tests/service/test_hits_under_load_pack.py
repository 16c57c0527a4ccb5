"""50 near copies of one solved pack_grocery task from 8 clients (tests/service/hits_under_load.py)."""

from __future__ import annotations

from tests.service.hits_under_load import near_copies_end_served_or_after_the_llm


def test_near_copies_from_eight_clients_end_served_or_after_the_llm(tmp_path, standin_url) -> None:
    near_copies_end_served_or_after_the_llm(tmp_path, standin_url, "pack_grocery", 2)
