"""The action vocabulary of the data contract: ids as Habitat orders them, the text tokens a
trainer reads, and the label length (the next 4 actions, padded with STOP after STOP).

The simulator's action model (`world.actions.Action`) uses the same ids; a test holds the
two together.
"""

from __future__ import annotations

TOKENS = ("stop", "forward", "left", "right")  # index = action id
STOP = 0
LABEL_LEN = 4


def pad(actions: list[int]) -> list[int]:
    """The first LABEL_LEN actions, padded with STOP."""
    out = [int(a) for a in actions[:LABEL_LEN]]
    return out + [STOP] * (LABEL_LEN - len(out))
