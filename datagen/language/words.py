"""Small word helpers shared by every generator."""

from __future__ import annotations

import numpy as np

NUMBER_WORDS = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "eleven",
                "twelve", "thirteen", "fourteen", "fifteen", "sixteen", "seventeen", "eighteen", "nineteen", "twenty")

NOUNS = {"tv": "tv", "picture": "painting", "door": "doorway", "shelf": "bookshelf", "table": "table"}


def noun(category: str) -> str:
    return NOUNS.get(category, category)


def number(n: int, rng: np.random.Generator | None = None) -> str:
    """A count in words (or, sometimes, digits)."""
    if n < len(NUMBER_WORDS) and (rng is None or rng.random() < 0.7):
        return NUMBER_WORDS[n]
    return str(n)


def pick(rng: np.random.Generator, options):
    return options[int(rng.integers(len(options)))]


def capitalize(text: str) -> str:
    return text[:1].upper() + text[1:]


def article(word: str) -> str:
    return "an" if word[:1] in "aeiou" else "a"
