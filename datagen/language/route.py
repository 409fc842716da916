"""Route instructions from a trajectory and its scene: R2R-like (1-3 sentences) and RxR-like
(a longer, situated paragraph with counted steps).

A route is cut into legs, one per landmark. For each leg the generator reads off the
trajectory: the turn at its start, the rooms it leaves and enters, a salient object it
passes, and the landmark it ends at. Sentence shapes and verbs are drawn from several
templates per situation. Every object named is on or beside the route (its footprint within
`BESIDE_M` of a pose of the trajectory) and returned in `mentions`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from datagen.language.referring import Reference
from datagen.language.words import capitalize, number, pick
from datagen.world.actions import Action, Pose
from datagen.world.navmap import NavMap

BESIDE_M = 1.0


@dataclass(frozen=True)
class Leg:
    turn: str  # "", "left", "right", "around", "slightly left", "slightly right"
    rooms: tuple[str, ...]  # room types in order of visit, the leg's start room first
    forward_steps: int
    passed: Reference | None
    target: Reference
    last: bool


@dataclass(frozen=True)
class Instruction:
    text: str
    style: str
    mentions: tuple[str, ...]


def _turn_name(net_turns: int) -> str:
    deg = net_turns * 30
    if abs(deg) >= 150:
        return "around"
    if abs(deg) >= 60:
        return "left" if deg > 0 else "right"
    if abs(deg) >= 30:
        return "slightly left" if deg > 0 else "slightly right"
    return ""


def cut_legs(navmap: NavMap, poses: list[Pose], actions: list[int], legs: list[int], targets: list[Reference],
             references: dict[str, Reference]) -> list[Leg]:
    """Read each leg of the route off the trajectory."""
    spec = navmap.spec
    out = []
    for leg, target in enumerate(targets):
        steps = [t for t, l in enumerate(legs) if l == leg]
        if not steps:
            continue
        net = 0
        for t in steps:
            if actions[t] == Action.FORWARD:
                break
            net += 1 if actions[t] == Action.TURN_LEFT else -1 if actions[t] == Action.TURN_RIGHT else 0
        rooms: list[str] = []
        for t in steps:
            room = navmap.room_at(poses[t][0], poses[t][1])
            rtype = spec.room(room).type if room else None
            if rtype and (not rooms or rooms[-1] != rtype):
                rooms.append(rtype)
        passed = _passed_object(spec, poses, steps, target, references)
        forward = sum(1 for t in steps if actions[t] == Action.FORWARD)
        out.append(Leg(_turn_name(net), tuple(rooms), forward, passed, target, leg == len(targets) - 1))
    return out


def _passed_object(spec, poses, steps, target: Reference, references) -> Reference | None:
    """A salient object beside the middle of the leg (not the leg's landmark)."""
    if len(steps) < 6:
        return None
    middle = [poses[t] for t in steps[len(steps) // 4: 3 * len(steps) // 4]]
    best, best_d = None, math.inf
    for oid, ref in references.items():
        if oid in target.mentions or "relation" in ref.attributes:
            continue
        obj = spec.object(oid)
        if obj.category == "picture":
            continue
        d = min(obj.distance_to(p[0], p[1]) for p in middle)
        if d < min(best_d, BESIDE_M):
            best, best_d = ref, d
    return best


# -- R2R -------------------------------------------------------------------------------------
def _turn_clause(rng, turn: str) -> str:
    if turn == "around":
        return pick(rng, ["turn around", "turn all the way around", "face the other way"])
    if turn in ("left", "right"):
        return pick(rng, [f"turn {turn}", f"make a {turn}", f"take a {turn} turn", f"turn to your {turn}"])
    if turn:
        return pick(rng, [f"bear {turn.split()[1]}", f"turn {turn}", f"veer {turn.split()[1]}"])
    return ""


def _move_clause(rng, leg: Leg) -> str:
    if len(leg.rooms) >= 2:
        start, end = leg.rooms[0], leg.rooms[-1]
        middle = leg.rooms[1:-1]
        via = f" through the {middle[0]}" if middle else ""
        return pick(rng, [f"walk out of the {start}{via} and into the {end}",
                          f"leave the {start} and go{via} into the {end}",
                          f"exit the {start}{via} and enter the {end}",
                          f"head out of the {start}{via} into the {end}"])
    return pick(rng, ["walk forward", "go straight ahead", "walk ahead", "continue forward", "move ahead"])


def _past_clause(rng, leg: Leg) -> str:
    if leg.passed is None:
        return ""
    return pick(rng, [f" past {leg.passed.text}", f", passing {leg.passed.text},", f" going by {leg.passed.text}"])


def _end_clause(rng, leg: Leg) -> str:
    t = leg.target.text
    if leg.last:
        return pick(rng, [f"Stop next to {t}.", f"Wait by {t}.", f"Stop when you reach {t}.", f"Stop in front of {t}.",
                          f"Your goal is {t}; stop there."])
    return pick(rng, [f"Walk to {t}.", f"Head toward {t}.", f"Go up to {t}.", f"Make your way to {t}."])


def r2r(rng: np.random.Generator, legs: list[Leg]) -> str:
    sentences = []
    for leg in legs:
        turn = _turn_clause(rng, leg.turn)
        move = _move_clause(rng, leg) + _past_clause(rng, leg)
        first = f"{turn} and {move}" if turn else move
        sentences.append(capitalize(first.rstrip(",")) + ".")
        sentences.append(_end_clause(rng, leg))
    text = " ".join(sentences)
    # R2R instructions are short: merge pairs into 1-3 sentences
    if len(sentences) > 3:
        merged = []
        for k in range(0, len(sentences), 2):
            a = sentences[k].rstrip(".")
            b = sentences[k + 1] if k + 1 < len(sentences) else ""
            merged.append(f"{a}, then {b[:1].lower() + b[1:]}" if b else a + ".")
        text = " ".join(merged)
    return text


# -- RxR -------------------------------------------------------------------------------------
def rxr(rng: np.random.Generator, legs: list[Leg]) -> str:
    parts = []
    if legs and legs[0].rooms:
        parts.append(pick(rng, [f"You are starting in the {legs[0].rooms[0]}.", f"You begin in the {legs[0].rooms[0]}.",
                                f"You are standing in the {legs[0].rooms[0]}."]))
    for k, leg in enumerate(legs):
        turn = _turn_clause(rng, leg.turn)
        if turn:
            parts.append(capitalize(pick(rng, [f"{turn} first.", f"{turn} so that you face the way out.",
                                               f"now {turn}."] if k else [f"{turn}.", f"first {turn}."])))
        steps = number(max(leg.forward_steps, 1), rng)
        if len(leg.rooms) >= 2:
            parts.append(capitalize(f"{_move_clause(rng, leg)}, about {steps} steps in all{_past_clause(rng, leg)}".rstrip(",") + "."))
        else:
            parts.append(capitalize(pick(rng, [f"walk forward about {steps} steps{_past_clause(rng, leg)}",
                                               f"take about {steps} steps ahead{_past_clause(rng, leg)}",
                                               f"go straight for roughly {steps} steps{_past_clause(rng, leg)}"]).rstrip(",") + "."))
        t = leg.target.text
        if leg.last:
            parts.append(pick(rng, [f"You should now see {t} right in front of you. Stop there, you have finished.",
                                    f"{capitalize(t)} is in front of you now; stop next to it. You are done.",
                                    f"Stop when {t} is right in front of you. That is the end of your route."]))
        else:
            parts.append(pick(rng, [f"You should now see {t}; walk up to it.", f"Go toward {t}.",
                                    f"Keep going until you reach {t}."]))
    return " ".join(parts)


def describe(rng: np.random.Generator, style: str, legs: list[Leg]) -> Instruction:
    text = r2r(rng, legs) if style == "r2r" else rxr(rng, legs)
    mentions = []
    for leg in legs:
        for ref in (leg.passed, leg.target):
            if ref is not None:
                mentions.extend(m for m in ref.mentions if m not in mentions)
    return Instruction(text, style, tuple(mentions))
