"""A fifth task, defined outside datagen the way a user would: "Go to the kitchen."

One module, one `register()` call, one recipe key (`roomnav_samples`). The expert walks the
geodesic to a free cell near the middle of a room of a type the scene has once, and STOPs.
"""

from __future__ import annotations

import numpy as np

from datagen.episode import EpisodePlan, InstructionText
from datagen.errors import EpisodeSamplingError
from datagen.tasks import Task, register
from datagen.tasks.common import main_component, path_length, random_start, spl
from datagen.world.actions import Action, step
from experts.geodesic import GeodesicFollower


class RoomNavTask(Task):
    name = "roomnav"
    success_m = 1.0
    mean_frames = 30.0

    def plan_episode(self, ctx, rng, meta, embodiment, max_steps, expert):
        navmap = ctx.navmap(embodiment.radius)
        reachable = main_component(navmap)
        start = random_start(navmap, reachable, rng)
        types = [r.type for r in ctx.spec.rooms]
        here = navmap.room_at(start.x, start.y)
        rooms = [r for r in ctx.spec.rooms if r.id != here and types.count(r.type) == 1]
        if not rooms:
            raise EpisodeSamplingError("no other room of a unique type")
        room = rooms[int(rng.integers(len(rooms)))]
        ii, jj = np.nonzero(reachable & (navmap.rooms == ctx.spec.rooms.index(room)))
        if len(ii) == 0:
            raise EpisodeSamplingError(f"{room.id} cannot be reached")
        cx, cy = room.center
        centres = [navmap.frame.to_world(int(i), int(j)) for i, j in zip(ii, jj)]
        gx, gy = min(centres, key=lambda c: (c[0] - cx) ** 2 + (c[1] - cy) ** 2)
        field = navmap.geodesic_field(navmap.point_goal(gx, gy), ("roomnav", round(gx, 4), round(gy, 4)))
        follower, pose, actions, poses = GeodesicFollower(navmap), start, [], []
        while len(actions) < max_steps:
            a = follower.act(field, pose)
            actions.append(int(a))
            poses.append(pose)
            if a == Action.STOP:
                break
            pose, _ = step(pose, a, navmap)
        final = poses[-1]
        dist = float(np.hypot(final.x - gx, final.y - gy))
        success = actions[-1] == Action.STOP and dist <= self.success_m
        shortest, path = navmap.distance(field, start.x, start.y), path_length(poses)
        eid = meta["episode_id"]
        return EpisodePlan(
            episode_id=eid, task=self.name, source=meta["source"], split=meta["split"], index=meta["index"],
            scene_seed=ctx.spec.seed, embodiment=embodiment, actions=actions, poses=poses,
            instructions=[InstructionText(f"{eid}-gen", "generated", "roomnav", f"Go to the {room.type}.")],
            goal={"type": "room", "room": room.id, "room_type": room.type, "x": gx, "y": gy},
            success=bool(success),
            metrics={"path_length": path, "geodesic_distance": shortest, "spl": spl(success, shortest, path),
                     "distance_to_goal": dist, "steps": len(actions)},
            expert="shortest-path")


register(RoomNavTask())
