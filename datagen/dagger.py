"""A learner in the loop: drive an episode with a policy, label every visited state with the
expert, and score policies (`datagen eval`).

The task samples the episode as for ground truth (same start, route, instruction); then
each step the frame is rendered at the learner's pose, the learner is asked for its
actions, the relabeler gives the expert's next 4 from that pose, and a coin with
probability beta (or being lost) decides whose first action is executed. Every frame
rendered is stored, and every episode is kept with its success flag.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from datagen.config import RolloutConfig
from datagen.episode import EpisodePlan
from datagen.policies import EpisodeInfo, Policy, check_actions
from datagen.rng import make_rng
from datagen.world.actions import Action, step
from experts.dagger import ObjectRelabeler, Relabeler

SUCCESS_M = 3.0  # VLN
DRIVEN_TASKS = ("vln", "objectnav")  # tasks with a relabeler: DAgger and eval


@dataclass
class Driven:
    plan: EpisodePlan
    jpegs: list[bytes]


def drive(ctx, gt: EpisodePlan, policy: Policy, beta: float, rng: np.random.Generator, max_steps: int,
          source: str, sim=None, jpeg_quality: int = 90, takeover: bool = True) -> Driven:
    """One episode driven by `policy` from `gt`'s start. With a `sim`, frames are rendered
    (and returned as JPEG) at every visited pose; without, the policy gets no frame."""
    from datagen.rollout import encode_jpeg

    emb = gt.embodiment
    navmap = ctx.navmap(emb.radius)
    relabeler, goal_distance, success_m, reference = _goal(ctx, gt, navmap)
    text = gt.instruction.text
    eid = gt.episode_id.replace(f"-{gt.source}-", f"-{source}-", 1)
    policy.reset(EpisodeInfo(eid, gt.task, text, gt.goal))
    if sim is not None:
        sim.set_fov(emb.hfov_deg)
    privileged = getattr(policy, "privileged", False)
    pose = gt.poses[0]
    poses, actions, labels, actors, learned, jpegs = [], [], [], [], [], []
    for _ in range(max_steps):
        label = relabeler.label(pose)
        frame = sim.render(pose, emb.camera_height) if sim is not None else None
        if frame is not None:
            jpegs.append(encode_jpeg(frame, jpeg_quality))
        if privileged:
            policy.label = label
        learner = check_actions(policy.act(frame, text), "the policy")
        expert_turn = bool(rng.random() < beta)  # drawn every step: the coin sequence is the episode's own
        lost = relabeler.lost(pose) if takeover else False
        by_expert = expert_turn or lost
        action = label[0] if by_expert else learner[0]
        poses.append(pose)
        actions.append(int(action))
        labels.append(label)
        actors.append("expert" if by_expert else "learner")
        learned.append(learner + [int(Action.STOP)] * (4 - len(learner)))
        if action == Action.STOP:
            break
        pose, _ = step(pose, action, navmap)
    dist = goal_distance(poses[-1])
    stopped = actions[-1] == Action.STOP
    success = stopped and dist <= success_m
    path = sum(math.hypot(b.x - a.x, b.y - a.y) for a, b in zip(poses, poses[1:]))
    oracle = min(goal_distance(p) for p in poses) <= success_m
    metrics = {"path_length": path, "geodesic_distance": gt.metrics.get("geodesic_distance", 0.0),
               "reference_path_length": reference, "distance_to_goal": dist,
               "spl": reference / max(path, reference, 1e-9) if success else 0.0,
               "oracle_success": bool(oracle), "steps": len(actions), "stopped": bool(stopped), "beta": beta,
               "learner_steps": actors.count("learner"), "expert_steps": actors.count("expert")}
    plan = replace(gt, episode_id=eid, source=source, actions=actions, poses=poses, labels=labels,
                   success=bool(success), metrics=metrics, expert=f"dagger-relabel (beta {beta:.4g})",
                   instructions=[replace(gt.instruction, instruction_id=gt.instruction.instruction_id.replace(
                       gt.episode_id, eid, 1))],
                   extra={"actors": actors, "learner_actions": learned})
    return Driven(plan, jpegs)


def _goal(ctx, gt: EpisodePlan, navmap):
    """(relabeler, distance to the goal from a pose, success radius, reference length for SPL)."""
    if gt.task == "vln":
        gx, gy = gt.goal["x"], gt.goal["y"]
        ref = float(gt.metrics.get("reference_path_length", gt.metrics.get("path_length", 0.0)))
        return (Relabeler(navmap, [tuple(w) for w in gt.goal["waypoints"]], gt.poses),
                lambda p: math.hypot(p[0] - gx, p[1] - gy), SUCCESS_M, ref)
    if gt.task == "objectnav":
        from datagen.tasks import objectnav
        from experts.explorer import APPROACH_M

        instances = [o for o in ctx.spec.objects if o.id in set(gt.goal["instances"])]
        return (ObjectRelabeler(navmap, instances, gt.poses, APPROACH_M),
                lambda p: min(o.distance_to(p[0], p[1]) for o in instances), objectnav.SUCCESS_M,
                float(gt.metrics["geodesic_distance"]))
    raise ValueError(f"no relabeler for task {gt.task}")


def episode_rng(config: RolloutConfig, index: int) -> np.random.Generator:
    return make_rng(config.seed, "dagger", config.task, config.split, config.dagger_round, index)


# -- eval ---------------------------------------------------------------------------------
def evaluate(policy_spec: str, task: str = "vln", split: str = "val", episodes: int = 20, seed: int = 0,
             width: int = 224, height: int = 224, max_steps: int = 500, timeout_s: float = 10.0,
             progress: bool = False) -> dict:
    """The learner alone (beta 0, no takeover) on held-out episodes: SR, OS, SPL, NE, TL.
    NE is the final distance to the goal point (VLN) or to the nearest instance (ObjectNav)."""
    from tqdm import tqdm

    from datagen import policies
    from datagen.episode import SceneContext
    from datagen.runner import plan_one, scene_seed
    from datagen.world import scenegen
    from datagen.world.sim import Sim

    config = RolloutConfig(task=task, split=split, seed=seed, width=width, height=height, max_steps=max_steps)
    if task not in DRIVEN_TASKS:
        from datagen.errors import ConfigError

        raise ConfigError(f"datagen eval scores {' and '.join(DRIVEN_TASKS)}; --task {task} is not wired up yet")
    policy = policies.load(policy_spec, timeout_s=timeout_s)
    rows, dropped = [], {"expert_failed": 0, "unsampled": 0, "policy_failed": 0}
    ctx = sim = None
    try:
        for index in tqdm(range(episodes), unit="ep", desc="eval", disable=not progress):
            seed_k = scene_seed(config, index)
            if ctx is None or ctx.spec.seed != seed_k:
                ctx = SceneContext.build(scenegen.generate(seed_k, max_radius=max(0.3, config.radius_m[1])))
                if sim is not None:
                    sim.close()
                sim = Sim(ctx.spec, width, height, config.hfov_deg) if policy.needs_frames else None
            gt, why = plan_one(config, ctx, index)
            if gt is None:
                dropped[why] += 1
                continue
            try:
                d = drive(ctx, gt, policy, 0.0, np.random.default_rng(0), max_steps, "eval", sim, takeover=False)
            except policies.PolicyError:
                dropped["policy_failed"] += 1
                continue
            rows.append(d.plan.metrics | {"success": d.plan.success})
    finally:
        if sim is not None:
            sim.close()
        policy.close()
    return summarize(rows) | {"policy": policy_spec, "task": task, "split": split, "dropped": dropped}


def summarize(rows: list[dict]) -> dict:
    if not rows:
        return {"episodes": 0}
    mean = lambda k: round(float(np.mean([r[k] for r in rows])), 4)  # noqa: E731
    return {"episodes": len(rows), "SR": mean("success"), "OS": mean("oracle_success"), "SPL": mean("spl"),
            "NE": mean("distance_to_goal"), "TL": mean("path_length"), "steps": mean("steps")}


def table(result: dict) -> str:
    keys = ("episodes", "SR", "OS", "SPL", "NE", "TL", "steps")
    head = "  ".join(f"{k:>8s}" for k in keys)
    vals = "  ".join(f"{result.get(k, float('nan')):>8.3f}" if k != "episodes" else f"{result.get(k, 0):>8d}"
                     for k in keys)
    return f"{head}\n{vals}"


# -- the loop -------------------------------------------------------------------------------
def run_rounds(policy_spec: str, out, task: str = "vln", rounds: int = 1, shards: int = 2,
               episodes_per_shard: int = 8, width: int = 224, height: int = 224, beta_p: float = 0.75,
               seed: int = 0, workers: int = 1, max_steps: int = 500, retrain: bool = False,
               eval_episodes: int = 10, timeout_s: float = 10.0, resume: bool = False, progress: bool = True,
               command: str = "", say=print) -> list[dict]:
    """Rounds 1..R: roll out with source dagger-r<k> and beta = beta_p ** k, score the
    learner on val, and (with `retrain`) refit the baseline on all data so far."""
    from pathlib import Path

    from datagen import policies, runner
    from datagen.errors import ConfigError
    from datagen.store import layout
    from datagen.store.sha import write_json_atomic

    out = Path(out)
    if rounds < 1:
        raise ConfigError(f"--rounds must be >= 1, got {rounds}")
    policies.load(policy_spec, timeout_s=timeout_s).close()  # a bad --policy fails before any work
    current, records = policy_spec, []
    for k in range(1, rounds + 1):
        config = RolloutConfig(task=task, seed=seed, source=f"dagger-r{k}", episodes_per_shard=episodes_per_shard,
                               width=width, height=height, max_steps=max_steps, policy=current,
                               policy_digest=policies.digest(current), dagger_round=k, beta_p=beta_p,
                               policy_timeout_s=timeout_s)
        report = runner.run(config, shards, out, workers=workers, resume=resume, progress_bar=progress,
                            command=command)
        say(f"round {k}: beta {config.beta:.3f}, policy {current}: {report.episodes} episodes, "
            f"{report.frames} frames" + (f", dropped {report.dropped}" if any(report.dropped.values()) else ""))
        record = {"round": k, "beta": config.beta, "policy": current, "policy_digest": config.policy_digest,
                  "config_hash": config.config_hash, "episodes": report.episodes, "frames": report.frames,
                  "dropped": report.dropped}
        if eval_episodes > 0:
            record["eval"] = evaluate(current, task, "val", eval_episodes, seed, width, height, max_steps, timeout_s)
            say(f"round {k} eval on {eval_episodes} val episodes (learner alone):\n{table(record['eval'])}")
        if retrain:
            from datagen.policies.baseline import train

            roots = [out] + [Path(r) for r in _trained_on(current) if Path(r).resolve() != out.resolve()]
            ckpt = train(roots, task).save(out / "policies" / f"baseline-r{k}.npz")
            record["retrained"] = str(ckpt)
            current = str(ckpt)
            say(f"round {k}: retrained the baseline on {', '.join(map(str, roots))} -> {ckpt}")
        records.append(record)
        with runner.OutputLock(out):
            m = runner.load_dataset_manifest(out)
            m["dagger"] = [r for r in m.get("dagger", []) if r["round"] != k] + [record]
            write_json_atomic(layout.dataset_manifest(out), m)
    return records


def _trained_on(spec: str) -> list[str]:
    """The datasets a baseline checkpoint was fitted on (so retraining keeps them)."""
    from datagen.policies.baseline import BaselinePolicy

    if not spec.endswith(".npz"):
        return []
    return list(BaselinePolicy.load(spec).meta.get("roots", []))
