"""The offline rephraser: a curated navigation lexicon and a few sentence rewrites.

Phrase swaps (verbs of motion, turns, passing, entering and leaving, stopping, starting and
finishing), connectives, sentence split and merge, imperative to second person, and, for
the one-line tasks, whole templates ("Search for a chair." -> "Can you locate a chair?").
Nouns change only through curated synonyms (couch/sofa, tv/television), never a
dictionary. Deterministic: the generator decides every choice.
"""

from __future__ import annotations

import re

import numpy as np

from datagen.language.words import capitalize, pick

# each group: phrases that mean the same here; any member may become any other
PHRASES = (
    ("walk", "go", "head", "move"),
    ("take a left turn", "turn left", "make a left", "hang a left"),
    ("take a right turn", "turn right", "make a right", "hang a right"),
    ("veer left", "bear left", "curve left"),
    ("veer right", "bear right", "curve right"),
    ("turn all the way around", "turn around", "make a full turn around", "spin around"),
    ("continue forward", "keep going forward", "carry on forward", "go on forward"),
    ("keep going until you reach", "continue until you get to", "carry on until you arrive at"),
    ("past the", "passing the", "going by the", "going past the"),
    ("leave the", "exit the", "walk out of the", "step out of the"),
    ("head out of the", "go out of the", "make your way out of the"),
    ("go into the", "enter the", "step into the", "walk into the"),
    ("make your way to", "head to", "proceed to", "go over to"),
    ("go toward", "head toward", "move toward", "walk toward"),
    ("stop there", "wait there", "halt there", "come to a stop there"),
    ("stop next to it", "wait next to it", "halt beside it", "stop beside it"),
    ("stop when", "come to a stop when", "halt when", "wait when"),
    ("you begin in", "you start in", "you are starting in", "your start is in"),
    ("you are done", "you have finished", "that completes the route", "your route is complete"),
    ("that is the end of your route", "this is where your route ends", "you have arrived"),
    ("about", "roughly", "approximately"),
    ("in all", "in total", "altogether"),
    ("your goal is", "your destination is", "you are heading for"),
    ("in front of you", "ahead of you", "before you"),
    ("first", "to begin with", "before anything else"),
    ("until you reach", "until you get to", "till you reach", "up to the point where you reach"),
    ("is right in front of you", "is directly ahead of you", "is straight ahead of you"),
    ("go through", "pass through", "walk through", "cut through"),
    ("toward", "towards", "in the direction of"),
    ("steps", "paces", "strides"),
    ("and go", "and then go", "and head"),
    ("now", "next", "at this point"),
)
NOUN_SYNONYMS = (("couch", "sofa"), ("tv", "television"))
CONNECTIVES = (", then ", ", and then ", ", after that ", ", and next ")

OBJECTNAV = ("Search for {o}.", "Find {o}.", "Can you locate {o}?", "Look for {o}.", "Go find {o}.",
             "Locate {o}, please.", "Please find {o}.", "Your task: find {o}.", "Track down {o}.",
             "Navigate to {o}.", "Explore until you find {o}.", "Where is {o}? Go there.")
FOLLOW = ("Follow the {d}.", "Keep following the {d}.", "Stay behind the {d}.", "Walk after the {d}.",
          "Go after the {d} and keep up.", "Track the {d} as they walk.", "Keep close behind the {d}.",
          "Trail the {d}.", "Please follow the {d}.", "Stick with the {d} wherever they walk.")
EQA_COLOR = ("What color is {o}?", "What is the color of {o}?", "What color would you say {o} is?",
             "Tell me what color {o} is.", "Can you tell me what color {o} is?", "Do you know what color {o} is?",
             "What colour is {o}?", "Find out: what color is {o}?")
EQA_ROOM = ("What room is {o} located in?", "What room is {o} in?", "In what room can {o} be found?",
            "Tell me what room {o} is in.", "Can you find out what room {o} is located in?",
            "What room would you find {o} in?")


def _swap(rng, text: str, group: tuple[str, ...], k: int) -> str:
    """Replace the k-th found member of a phrase group by another member."""
    pattern = re.compile(r"\b(" + "|".join(re.escape(p) for p in sorted(group, key=len, reverse=True)) + r")\b",
                         re.IGNORECASE)
    hits = list(pattern.finditer(text))
    if not hits:
        return text
    m = hits[k % len(hits)]
    found = m.group(0)
    choice = pick(rng, [p for p in group if p != found.lower()])
    if found[:1].isupper():
        choice = capitalize(choice)
    return text[:m.start()] + choice + text[m.end():]


def _count(text: str, group: tuple[str, ...]) -> int:
    return len(re.findall(r"\b(" + "|".join(map(re.escape, group)) + r")\b", text, re.IGNORECASE))


def _sentences(text: str) -> list[str]:
    return [s for s in re.split(r"(?<=[.!?])\s+", text.strip()) if s]


def _merge(rng, text: str) -> str:
    """Two sentences into one with a connective."""
    ss = _sentences(text)
    if len(ss) < 2:
        return text
    k = int(rng.integers(len(ss) - 1))
    a, b = ss[k].rstrip(".!?"), ss[k + 1]
    joined = a + pick(rng, CONNECTIVES) + b[:1].lower() + b[1:]
    return " ".join(ss[:k] + [joined] + ss[k + 2:])


def _split(rng, text: str) -> str:
    """One sentence at a connective into two."""
    m = list(re.finditer(r",? (?:and )?then ", text))
    if not m:
        return text
    c = m[int(rng.integers(len(m)))]
    rest = text[c.end():]
    return text[:c.start()] + ". " + pick(rng, ["Then ", "After that, ", "Next, "]) + rest


def _second_person(rng, text: str) -> str:
    ss = _sentences(text)
    first = ss[0]
    if first.lower().startswith(("you ", "your ", "please ", "now ", "first")):
        return text
    lead = pick(rng, ["You should ", "Please ", "You will ", "You need to "])
    ss[0] = lead + first[:1].lower() + first[1:]
    return " ".join(ss)


def _nouns(rng, text: str) -> str:
    for a, b in NOUN_SYNONYMS:
        if rng.random() < 0.5:
            text = re.sub(rf"\b{a}\b", b, text) if re.search(rf"\b{a}\b", text) else re.sub(rf"\b{b}\b", a, text)
    return text


def rephrase_route(rng, text: str) -> str:
    out = text
    groups = [g for g in PHRASES if re.search(r"\b(" + "|".join(map(re.escape, g)) + r")\b", out, re.IGNORECASE)]
    for g in groups:  # most phrases change, each occurrence its own way
        if rng.random() < 0.85:
            for k in range(_count(out, g)):
                out = _swap(rng, out, g, k)
    edits = [_merge, _split, _second_person, _nouns]
    for e in rng.permutation(len(edits))[: int(rng.integers(1, 3))]:
        out = edits[int(e)](rng, out)
    return out


def rephrase_search(rng: np.random.Generator, text: str) -> str:
    """"Search for a chair." in other words (ObjectNav)."""
    m = re.match(r"^search for (an? \w+)\.$", text.strip(), re.IGNORECASE)
    return _nouns(rng, pick(rng, OBJECTNAV).format(o=m.group(1))) if m else rephrase_route(rng, text)


def rephrase_follow(rng: np.random.Generator, text: str) -> str:
    """"Follow the man in ..." in other words, the description kept whole."""
    m = re.search(r"\bthe ((?:man|woman) .*?)(?: wherever they go)?\.$", text.strip())
    return pick(rng, FOLLOW).format(d=m.group(1)) if m else rephrase_route(rng, text)


def rephrase_question(rng: np.random.Generator, text: str) -> str:
    """An EQA question in other words: what colour, or what room."""
    m = re.match(r"^what color is (the .+)\?$", text.strip(), re.IGNORECASE)
    if m:
        return _nouns(rng, pick(rng, EQA_COLOR).format(o=m.group(1)))
    m = re.match(r"^what room is (the .+) located in\?$", text.strip(), re.IGNORECASE)
    if m:
        return _nouns(rng, pick(rng, EQA_ROOM).format(o=m.group(1)))
    return rephrase_route(rng, text)
