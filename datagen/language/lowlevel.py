"""Low-level instructions: windows of under 20 steps cut from a trajectory, their actions
spelled out ("Move forward 4 steps, then turn right 90 degrees.").

A window S..E covers frames S..E; the instruction run-length-encodes the actions taken
between them (a_S .. a_{E-1}, never a STOP), and the sample at step T in the window is
labelled with the window's remaining actions then STOP. No frame is rendered for them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from datagen.language.words import capitalize, number, pick
from datagen.store.labels import pad
from datagen.store.layout import sample_id
from datagen.world.actions import Action

MAX_FRAMES = 20  # a window holds fewer than 20 steps: at most 19 actions
MIN_ACTIONS = 3
PAPER_SHARE = 70 / 640  # the paper's 70k low-level samples beside 640k VLN samples

_FORWARD = ("move forward", "go forward", "walk forward", "step forward", "go straight")
_TURN = ("turn {d}", "rotate {d}", "turn to the {d}", "turn {d}")
_THEN = (", then ", ", and then ", ". Then ", ". After that, ", ", next ")
_LAST = (", and finally ", ". Finally, ", ", then ")


def runs(actions) -> list[tuple[int, int]]:
    out: list[list[int]] = []
    for a in actions:
        if out and out[-1][0] == a:
            out[-1][1] += 1
        else:
            out.append([int(a), 1])
    return [(a, n) for a, n in out]


def _phrase(rng, action: int, n: int) -> str:
    if action == Action.FORWARD:
        unit = "step" if n == 1 else "steps"
        return f"{pick(rng, _FORWARD)} {number(n, rng)} {unit}"
    d = "left" if action == Action.TURN_LEFT else "right"
    verb = pick(rng, _TURN).format(d=d)
    if rng.random() < 0.35:
        return f"{verb} {30 * n} degrees"
    return f"{verb} {number(n, rng)} {'step' if n == 1 else 'steps'}"


def describe(rng: np.random.Generator, actions) -> str:
    parts = [_phrase(rng, a, n) for a, n in runs(actions)]
    text = parts[0]
    for k, p in enumerate(parts[1:], start=1):
        sep = pick(rng, _LAST) if k == len(parts) - 1 and len(parts) > 2 else pick(rng, _THEN)
        text += sep + p
    return capitalize(text) + "."


@dataclass(frozen=True)
class Window:
    start: int  # S: the first frame
    end: int  # E: the last frame; the actions described are a_S .. a_{E-1}
    instruction_id: str
    text: str


def cut(episode_id: str, actions, rng: np.random.Generator, share: float) -> list[Window]:
    """Windows of an expert trajectory (actions, the last a STOP) whose samples number about
    `share` times the trajectory's frames."""
    n_actions = len(actions) - 1
    if share <= 0 or n_actions < MIN_ACTIONS:
        return []
    budget = int(np.floor(share * len(actions) + rng.random()))  # stochastic rounding keeps the share on average
    starts, windows, tries = set(), [], 0
    while budget > 0 and tries < 50:
        tries += 1
        length = int(rng.integers(MIN_ACTIONS, min(MAX_FRAMES - 1, n_actions) + 1))  # actions in the window
        if length + 1 > budget:  # the last window fits the budget (or, if too short to cut, by chance)
            if budget - 1 < MIN_ACTIONS and rng.random() >= budget / (MIN_ACTIONS + 1):
                break
            length = max(budget - 1, MIN_ACTIONS)
        s = int(rng.integers(0, n_actions - length + 1))
        if s in starts:
            continue
        starts.add(s)
        e = s + length
        windows.append(Window(s, e, f"{episode_id}-low-{s}-{e}", describe(rng, actions[s:e])))
        budget -= length + 1
    return windows


def sample_rows(episode_id: str, task: str, actions, windows: list[Window]) -> dict:
    """The samples of the windows: one per frame S..E, labelled with the window's rest then STOP."""
    rows: dict[str, list] = {k: [] for k in ("sample_id", "episode_id", "task", "kind", "start_step", "step",
                                             "instruction_id", "instruction", "actions", "answer")}
    for w in windows:
        for t in range(w.start, w.end + 1):
            for k, v in (("sample_id", sample_id(episode_id, "lowlevel", w.start, t)), ("episode_id", episode_id),
                         ("task", task), ("kind", "lowlevel"), ("start_step", w.start), ("step", t),
                         ("instruction_id", w.instruction_id), ("instruction", w.text),
                         ("actions", label(actions, t, w.end)), ("answer", None)):
                rows[k].append(v)
    return rows


def instruction_rows(episode_id: str, windows: list[Window]) -> dict:
    return {"episode_id": [episode_id] * len(windows), "instruction_id": [w.instruction_id for w in windows],
            "source": ["lowlevel"] * len(windows), "style": ["lowlevel"] * len(windows),
            "text": [w.text for w in windows]}


def label(actions, t: int, end: int) -> list[int]:
    return pad(list(actions[t:end]))
