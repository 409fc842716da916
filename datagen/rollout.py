"""Drive one episode: the task plans it on the navmap, the simulator renders one frame per
step, and the trajectory becomes rows: one episode, its frames, its samples, its instructions.

Frames are rendered exactly once each, at the pose before each action, and stored once;
samples reference them by (episode_id, step) and carry no pixels.
"""

from __future__ import annotations

import json
from concurrent.futures import Executor
from dataclasses import dataclass

import numpy as np

from datagen.episode import EpisodePlan
from datagen.language import lowlevel
from datagen.store.jpeg import encode_jpeg
from datagen.store.layout import sample_id
from datagen.world.sim import Sim


@dataclass
class Trajectory:
    """(frame_t, pose_t, action_t) for every step of an episode; frames as JPEG bytes."""

    plan: EpisodePlan
    jpegs: list[bytes]


def render(sim: Sim, plan: EpisodePlan, jpeg_quality: int, encoder: Executor | None = None) -> Trajectory:
    """Render the frame of every step of a planned episode.

    With an `encoder` (a thread pool), JPEG encoding of frame t runs while frame t + 1
    renders: both release the GIL.
    """
    sim.set_fov(plan.embodiment.hfov_deg)
    h = plan.embodiment.camera_height
    humans = plan.extra.get("humans")  # key -> per-step (x, y, yaw, gait phase)

    def frame(t: int, pose):
        if humans is not None:
            sim.set_humans({k: v[t] for k, v in humans.items()})
        return sim.render(pose, h)

    if encoder is None:
        return Trajectory(plan, [encode_jpeg(frame(t, pose), jpeg_quality) for t, pose in enumerate(plan.poses)])
    futures = [encoder.submit(encode_jpeg, frame(t, pose), jpeg_quality) for t, pose in enumerate(plan.poses)]
    return Trajectory(plan, [f.result() for f in futures])


def sample_rows(plan: EpisodePlan) -> dict:
    """Nav samples: at every step T the video is frames 0..T and the label the next 4 actions."""
    n = len(plan.poses)
    ins = plan.instruction
    rows = {
        "sample_id": [sample_id(plan.episode_id, "nav", 0, t) for t in range(n)],
        "episode_id": [plan.episode_id] * n, "task": [plan.task] * n, "kind": ["nav"] * n,
        "start_step": [0] * n, "step": list(range(n)), "instruction_id": [ins.instruction_id] * n,
        "instruction": [ins.text] * n, "actions": [plan.label(t) for t in range(n)], "answer": [None] * n,
    }
    low = lowlevel.sample_rows(plan.episode_id, plan.task, plan.actions, plan.extra.get("lowlevel", ()))
    for k in rows:  # windows cut from the trajectory: no new frames
        rows[k] += low[k]
    if plan.answer is not None:
        for k, v in (("sample_id", sample_id(plan.episode_id, "answer", 0, n - 1)), ("episode_id", plan.episode_id),
                     ("task", plan.task), ("kind", "answer"), ("start_step", 0), ("step", n - 1),
                     ("instruction_id", ins.instruction_id), ("instruction", ins.text), ("actions", None),
                     ("answer", plan.answer)):
            rows[k].append(v)
    return rows


def episode_rows(traj: Trajectory) -> tuple[dict, dict, dict, dict]:
    """(episode, frames, samples, instructions) as column dicts for the sinks."""
    plan, emb = traj.plan, traj.plan.embodiment
    fx, fy, cx, cy = emb.intrinsics()
    m = plan.metrics
    episode = {
        "episode_id": plan.episode_id, "task": plan.task, "source": plan.source, "split": plan.split,
        "episode_index": plan.index, "scene_seed": plan.scene_seed, "instruction": plan.instruction.text,
        "goal": json.dumps(plan.goal, sort_keys=True), "num_frames": len(plan.poses), "success": plan.success,
        "spl": float(m.get("spl", 0.0)), "path_length": float(m.get("path_length", 0.0)),
        "geodesic_distance": float(m.get("geodesic_distance", 0.0)), "camera_height": emb.camera_height,
        "radius": emb.radius, "hfov_deg": emb.hfov_deg, "width": emb.width, "height": emb.height,
        "fx": fx, "fy": fy, "cx": cx, "cy": cy, "expert": plan.expert,
        "metrics": json.dumps(_plain(m), sort_keys=True),
    }
    n = len(plan.poses)
    frames = {
        "episode_id": [plan.episode_id] * n, "step": list(range(n)), "rgb": traj.jpegs,
        "x": [p[0] for p in plan.poses], "y": [p[1] for p in plan.poses], "yaw": [p[2] for p in plan.poses],
        "action": [int(a) for a in plan.actions],
        "actor": plan.extra.get("actors", ["expert"] * n), "learner_actions": plan.extra.get("learner_actions", [None] * n),
    }
    instructions = {
        "episode_id": [plan.episode_id] * len(plan.instructions),
        "instruction_id": [i.instruction_id for i in plan.instructions],
        "source": [i.source for i in plan.instructions], "style": [i.style for i in plan.instructions],
        "text": [i.text for i in plan.instructions],
    }
    return episode, frames, sample_rows(plan), instructions


def _plain(d: dict) -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, (np.floating, float)):
            out[k] = round(float(v), 6)
        elif isinstance(v, (np.integer, int, bool, np.bool_)):
            out[k] = v.item() if hasattr(v, "item") else v
        else:
            out[k] = v
    return out
