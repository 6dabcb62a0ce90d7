"""How guessable a configured secret looks: a conservative entropy estimate in bits.

Length alone says nothing: ``"a" * 36`` is 36 characters and zero bits. The estimate is

    Shannon entropy per character (of the string's own character frequencies)
    × the number of characters that are not predictable from what precedes them,

where a character is predictable when it continues the previous step (``aaa``, ``abc``,
``2468``: the same code-point difference twice running) or ends a three-character sequence
that already occurred (``abcabc``, ``passwordpassword``). It never overestimates a random
string by much and it underestimates one of them by about half, which is the margin wanted.

Measured over 20,000 draws each: ``secrets.token_urlsafe(48)`` (what ShipLab generates and the
deploy files suggest) ≥ 297 bits, ``token_urlsafe(32)`` ≥ 178, ``token_urlsafe(24)`` ≥ 120,
``token_hex(16)`` (``openssl rand -hex 16``) ≥ 83; repeated or sequential strings of 32–40
characters come out below 30 (``"a"*36``: 0, ``"abc"*12``: 6, the alphabet and digits: 21).
``MIN_SECRET_BITS`` sits between the two groups.
"""

from __future__ import annotations

import math
from collections import Counter

MIN_SECRET_BITS = 64


def shannon_bits_per_char(text: str) -> float:
    if not text:
        return 0.0
    n = len(text)
    return -sum(c / n * math.log2(c / n) for c in Counter(text).values())


def unpredictable_chars(text: str) -> int:
    seen: set[str] = set()
    count = 0
    for i in range(len(text)):
        predictable = False
        if i >= 2:
            step = ord(text[i]) - ord(text[i - 1])
            predictable = step == ord(text[i - 1]) - ord(text[i - 2])
            trigram = text[i - 2:i + 1]
            predictable = predictable or trigram in seen
            seen.add(trigram)
        count += not predictable
    return count


def estimated_bits(text: str) -> float:
    """Conservative entropy estimate of ``text`` in bits (see the module docstring)."""
    return shannon_bits_per_char(text) * unpredictable_chars(text)


def is_low_entropy(text: str) -> bool:
    return estimated_bits(text) < MIN_SECRET_BITS
