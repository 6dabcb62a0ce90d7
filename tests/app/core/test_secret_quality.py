"""The secret-quality estimate: generated secrets always pass, patterned strings never do."""

from __future__ import annotations

import secrets

import pytest

from app.core.secret_quality import MIN_SECRET_BITS, estimated_bits, is_low_entropy


@pytest.mark.parametrize("make", [
    lambda: secrets.token_urlsafe(48), lambda: secrets.token_urlsafe(32),
    lambda: secrets.token_urlsafe(24), lambda: secrets.token_hex(32), lambda: secrets.token_hex(16),
])
def test_generated_secrets_pass(make) -> None:  # type: ignore[no-untyped-def]
    assert all(not is_low_entropy(make()) for _ in range(2000))


@pytest.mark.parametrize("weak", [
    "a" * 36, "ab" * 18, "abc" * 12, "abcdefghijklmnopqrstuvwxyz0123456789", "0123456789" * 4,
    "passwordpasswordpasswordpassword", "a" * 35 + "b", "x1" * 16 + "y2" * 2,
    "ZYXWVUTSRQPONMLKJIHGFEDCBA987654",
])
def test_repeated_or_sequential_strings_fail(weak: str) -> None:
    assert estimated_bits(weak) < MIN_SECRET_BITS / 2
