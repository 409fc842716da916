"""Who drives an episode, behind one interface: the task's expert (its planned actions are
rendered as they are) or a learner policy (DAgger and `datagen eval`), which the task's
relabeler labels at every state it visits.

A driver turns a planned episode into a `Trajectory` (the plan as executed, one JPEG per
step), or raises `PolicyError` to have the episode dropped and counted.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np

from datagen.config import RolloutConfig
from datagen.episode import EpisodePlan
from datagen.identity import dagger_rng
from datagen.planning import Scene
from datagen.policies import EpisodeInfo, Policy, check_actions
from datagen.rollout import Trajectory, render
from datagen.store.jpeg import encode_jpeg
from datagen.store.labels import LABEL_LEN, pad
from datagen.tasks import get_task
from datagen.world.actions import Action, step
from datagen.world.sim import Sim

OFF_ROUTE_M = 1.0  # a visited state this far from the expert's route is off it (the states DAgger is for)


class Driver:
    needs_frames = True  # the shard loop keeps a renderer for it
    dropped_kinds: tuple[str, ...] = ()  # the reasons it may drop an episode, beyond planning's

    def drive(self, scene: Scene, sim: Sim | None, plan: EpisodePlan) -> Trajectory:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __enter__(self) -> "Driver":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class ExpertDriver(Driver):
    """The expert's planned actions, rendered; JPEG encoding of frame t runs in a thread
    while frame t + 1 renders (both release the GIL)."""

    def __init__(self, config: RolloutConfig):
        self.quality = config.jpeg_quality
        self.encoder = ThreadPoolExecutor(1)

    def drive(self, scene: Scene, sim: Sim | None, plan: EpisodePlan) -> Trajectory:
        return render(sim, plan, self.quality, self.encoder)

    def close(self) -> None:
        self.encoder.shutdown()


class PolicyDriver(Driver):
    """A learner drives from the planned episode's start (same route, same instruction).

    Each step the frame is rendered at the learner's pose, the learner is asked for its
    actions, the relabeler gives the expert's next 4 from that pose, and a coin with
    probability beta (or the learner being lost, with `takeover`) decides whose first action
    is executed. Every frame rendered is stored; every episode is kept with its success flag.
    """

    dropped_kinds = ("policy_failed",)

    def __init__(self, config: RolloutConfig, policy: Policy, beta: float, source: str, takeover: bool = True,
                 render_frames: bool = True):
        self.config, self.policy, self.beta, self.source, self.takeover = config, policy, beta, source, takeover
        self.needs_frames = render_frames
        self.task = get_task(config.task)

    def drive(self, scene: Scene, sim: Sim | None, gt: EpisodePlan) -> Trajectory:
        emb = gt.embodiment
        navmap = scene.ctx.navmap(emb.radius)
        rel = self.task.relabeling(scene.ctx, gt)
        eid = gt.episode_id.replace(f"-{gt.source}-", f"-{self.source}-", 1)
        text = gt.instruction.text
        self.policy.reset(EpisodeInfo(eid, gt.task, text, gt.goal))
        if sim is not None:
            sim.set_fov(emb.hfov_deg)
        privileged = getattr(self.policy, "privileged", False)
        rng = dagger_rng(self.config, gt.index)
        pose = gt.poses[0]
        poses, actions, labels, actors, learned, jpegs = [], [], [], [], [], []
        for _ in range(self.config.max_steps):
            label = rel.relabeler.label(pose, LABEL_LEN)
            frame = sim.render(pose, emb.camera_height) if sim is not None else None
            if frame is not None:
                jpegs.append(encode_jpeg(frame, self.config.jpeg_quality))
            if privileged:
                self.policy.label = label
            learner = check_actions(self.policy.act(frame, text), "the policy")
            expert_turn = bool(rng.random() < self.beta)  # drawn every step: the coin sequence is the episode's own
            lost = rel.relabeler.lost(pose) if self.takeover else False
            by_expert = expert_turn or lost
            action = label[0] if by_expert else learner[0]
            poses.append(pose)
            actions.append(int(action))
            labels.append(label)
            actors.append("expert" if by_expert else "learner")
            learned.append(pad(learner))
            if action == Action.STOP:
                break
            pose, _ = step(pose, action, navmap)
        dist = rel.goal_distance(poses[-1])
        stopped = actions[-1] == Action.STOP
        success = stopped and dist <= rel.success_m
        path = sum(math.hypot(b.x - a.x, b.y - a.y) for a, b in zip(poses, poses[1:]))
        oracle = min(rel.goal_distance(p) for p in poses) <= rel.success_m
        ref_xy = np.array([(p.x, p.y) for p in gt.poses])  # the expert's route, a pose every step
        off = int(sum(np.hypot(*(ref_xy - (p.x, p.y)).T).min() > OFF_ROUTE_M for p in poses))
        ref = rel.reference_m
        metrics = {"path_length": path, "geodesic_distance": gt.metrics.get("geodesic_distance", 0.0),
                   "reference_path_length": ref, "distance_to_goal": dist,
                   "spl": ref / max(path, ref, 1e-9) if success else 0.0,
                   "oracle_success": bool(oracle), "steps": len(actions), "stopped": bool(stopped), "beta": self.beta,
                   "learner_steps": actors.count("learner"), "expert_steps": actors.count("expert"),
                   "off_route_steps": off}
        plan = replace(gt, episode_id=eid, source=self.source, actions=actions, poses=poses, labels=labels,
                       success=bool(success), metrics=metrics, expert=f"dagger-relabel (beta {self.beta:.4g})",
                       instructions=[replace(gt.instruction, instruction_id=gt.instruction.instruction_id.replace(
                           gt.episode_id, eid, 1))],
                       extra={"actors": actors, "learner_actions": learned})
        return Trajectory(plan, jpegs)

    def close(self) -> None:
        self.policy.close()

