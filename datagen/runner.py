"""The runner: cut a run into shards, execute them, resume, report progress.

A shard is a pure function of (config, shard index): `run_shard` writes it whole (temp
directory, manifest last, rename) and returns its manifest. Shard k holds episodes
[k * E, (k + 1) * E) in index order; episode i draws its randomness from
(seed, task, split, i) and its scene from (seed, split, i // episodes_per_scene), so the
shard layout and the worker count change how work is grouped, never what is made.
Consecutive episodes share a scene, so scene generation, compilation, the renderer and
distance fields are reused within a shard.

Workers are processes started with `spawn` (never forked after an EGL context exists),
each with its own renderer and `LP_NUM_THREADS=0` (llvmpipe rasterizes in the calling
thread). A lock on the output root keeps two runs from writing the same dataset; it is a
`flock`, so the kernel releases it when a run dies.
"""

from __future__ import annotations

import fcntl
import json
import multiprocessing as mp
import os
import platform
import queue
import shutil
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, ThreadPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

from datagen.config import RolloutConfig
from datagen.errors import ConfigError, EpisodeSamplingError, StoreError
from datagen.rng import key_entropy, make_rng
from datagen.store import layout
from datagen.store.sha import write_json_atomic

SAMPLING_ATTEMPTS = 5
MAX_SHARDS = 1_000_000
MAX_WORKERS = 1024


def usable_cores() -> int:
    """Cores this process may run on: its CPU affinity (what taskset, cgroups and cluster
    schedulers grant), not the machine's count."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # no affinity on this OS
        return os.cpu_count() or 1


# -- what an episode and a scene are -------------------------------------------------------
def scene_seed(config: RolloutConfig, index: int) -> int:
    from datagen.world import scenegen

    lo, hi = scenegen.SPLITS[config.split]
    scene_index = index // config.episodes_per_scene
    return lo + key_entropy("scene-pick", config.seed, config.split, scene_index) % (hi - lo)


def shard_episodes(config: RolloutConfig, shard: int) -> range:
    e = config.episodes_per_shard
    return range(shard * e, (shard + 1) * e)


def shard_name(config: RolloutConfig, shard: int) -> layout.ShardName:
    return layout.ShardName(config.task, config.source, config.split, config.config_hash, shard)


def plan_one(config: RolloutConfig, ctx, index: int, keep_failures: bool = False):
    """Plan episode `index` on its scene; None (with a reason) if it cannot be made.

    An episode whose expert fails is dropped (None, "expert_failed") unless `keep_failures`,
    which benchmarks use to measure the expert."""
    from datagen.tasks import get_task
    from datagen.world.sim import Embodiment

    task = get_task(config.task)
    eid = layout.episode_id(config.task, config.source, config.split, config.seed, index)
    meta = {"episode_id": eid, "source": config.source, "split": config.split, "index": index}
    for attempt in range(SAMPLING_ATTEMPTS):
        rng = make_rng(config.seed, config.task, config.split, index, attempt)
        emb = Embodiment.sample(rng, config.width, config.height, config.camera_height_m, config.radius_m,
                                config.hfov_deg)
        try:
            plan = task.plan_episode(ctx, rng, meta, emb, config.max_steps, config.expert)
        except EpisodeSamplingError:
            continue
        if plan.success and config.task == "vln" and not config.policy:
            from datagen.language import lowlevel

            lowlevel.attach(plan, make_rng(config.seed, "lowlevel", config.split, index), config.lowlevel_share)
        return (plan, None) if plan.success or keep_failures else (None, "expert_failed")
    return None, "unsampled"


# -- one shard ---------------------------------------------------------------------------------
def run_shard(config: RolloutConfig, shard: int, root: Path, progress=None, plan_inline: bool = False,
              then: int | None = None) -> dict:
    """Write shard `shard` of `config` under `root` and return its manifest. `then`: the shard
    this process makes next, whose episodes the planner process starts on ahead of time."""
    from datagen import rollout
    from datagen.store.parquet_sink import ShardWriter
    from datagen.tasks import get_task
    from datagen.world.sim import Sim

    name = shard_name(config, shard)
    episodes = shard_episodes(config, shard)
    ahead = None if then is None else shard_episodes(config, then)
    dropped = {"expert_failed": 0, "unsampled": 0}
    header = {"config_hash": config.config_hash, "config": config.to_dict(), "task": config.task,
              "source": config.source, "split": config.split, "shard_index": shard,
              "episodes_range": [episodes.start, episodes.stop], "seed": config.seed, "renderer": renderer_stack()}
    if config.policy:
        header["dagger"] = {"round": config.dagger_round, "beta": config.beta, "beta_p": config.beta_p,
                            "policy": config.policy, "policy_digest": config.policy_digest}
        return _run_dagger_shard(config, episodes, root, name, header, progress, plan_inline, ahead)
    scenes = []
    with ShardWriter(root, name, header) as writer:
        with ThreadPoolExecutor(1) as encoder, _mcap(config, writer) as mcap:  # both closed before finish
            sim = occupancy = None
            for spec, plan, why in _planned(config, episodes, plan_inline, ahead):
                if plan is None:
                    dropped[why] += 1
                    if progress:
                        progress(1, 0)
                    continue
                if sim is None or sim.spec is not spec:
                    if sim is not None:
                        sim.close()
                    sim = Sim(spec, config.width, config.height, config.hfov_deg,
                              humans=getattr(get_task(config.task), "NEEDS_HUMANS", False))
                    scenes.append(spec.seed)
                    occupancy = None
                traj = rollout.render(sim, plan, config.jpeg_quality, encoder)
                rows = rollout.episode_rows(traj)
                writer.add_episode(*rows)
                if mcap is not None:
                    if occupancy is None:
                        occupancy = _occupancy(spec)
                    mcap.add_episode(rows[0], rows[1], [plan.label(t) for t in range(len(plan.poses))], spec,
                                     occupancy)
                if progress:
                    progress(1, len(traj.jpegs))
            if sim is not None:
                sim.close()
        return writer.finish({"dropped": dropped, "scenes": scenes})


def _run_dagger_shard(config: RolloutConfig, episodes: range, root: Path, name, header: dict, progress,
                      plan_inline: bool = False, ahead: range | None = None) -> dict:
    """A DAgger shard: the learner drives, so frames render as it goes (no planning ahead);
    an episode whose policy fails is dropped and counted, never half-written."""
    from datagen import dagger, policies, rollout
    from datagen.episode import SceneContext
    from datagen.store.parquet_sink import ShardWriter
    from datagen.world.sim import Sim

    dropped = {"expert_failed": 0, "unsampled": 0, "policy_failed": 0}
    failures: list[str] = []
    scenes, policy = [], policies.load(config.policy, timeout_s=config.policy_timeout_s)
    with ShardWriter(root, name, header) as writer, _mcap(config, writer) as mcap:
        sim = ctx = occupancy = None
        try:
            for spec, gt, why in _planned(config, episodes, plan_inline, ahead):
                if gt is not None and (ctx is None or ctx.spec is not spec):
                    if sim is not None:
                        sim.close()
                    ctx, occupancy = SceneContext.build(spec), None
                    sim = Sim(spec, config.width, config.height, config.hfov_deg)
                    scenes.append(spec.seed)
                d = None
                if gt is None:
                    dropped[why] += 1
                else:
                    try:
                        d = dagger.drive(ctx, gt, policy, config.beta, dagger.episode_rng(config, gt.index),
                                         config.max_steps, config.source, sim, config.jpeg_quality)
                    except policies.PolicyError as e:
                        dropped["policy_failed"] += 1
                        failures.append(f"{gt.episode_id}: {e}")
                    if d is not None:
                        rows = rollout.episode_rows(rollout.Trajectory(d.plan, d.jpegs))
                        writer.add_episode(*rows)
                        if mcap is not None:
                            occupancy = occupancy or _occupancy(spec)
                            mcap.add_episode(rows[0], rows[1], d.plan.labels, spec, occupancy)
                if progress:
                    progress(1, len(d.jpegs) if d is not None else 0)
        finally:
            if sim is not None:
                sim.close()
            policy.close()
        return writer.finish({"dropped": dropped, "scenes": scenes, "policy_failures": failures[:20]})


def _mcap(config: RolloutConfig, writer):
    """The MCAP sink of a shard when the config asks for one, else a do-nothing context."""
    import contextlib

    if not config.mcap:
        return contextlib.nullcontext(None)
    from datagen.store.mcap_sink import McapSink

    return McapSink(writer.path(layout.MCAP_FILE))


def _occupancy(spec):
    from datagen.world.navmap import occupancy

    occ, frame = occupancy(spec)
    return occ, frame.x0, frame.y0, frame.cell


def _planned(config: RolloutConfig, episodes: range, inline: bool = False, ahead: range | None = None):
    """(scene spec, plan or None, reason) for each episode, planned in a helper process
    (which goes on to the episodes `ahead` while these render, so the next shard's first
    scene is ready when its rendering starts).

    Planning (numpy and Python) and rendering (MuJoCo and llvmpipe) then run side by side
    on their own cores; a thread would fight the renderer for the GIL. When every core
    already renders (`inline`), a helper would only add a process per core: planning then
    runs in the rendering process (2 workers on 2 cores: 485 -> 540 frames/s). Results do
    not depend on where planning runs: each episode's randomness is its own.
    """
    if inline:
        yield from _plan_inline(config, episodes)
        return
    planner = _Planner.get()
    spec = None
    try:
        for new_spec, plan, why in planner.plan(config, episodes, ahead):
            spec = new_spec or spec  # the planner sends a scene once, with its first episode
            yield spec, plan, why
    except BaseException:
        _Planner.close()  # it may hold work for episodes nobody will read
        raise


def _scene_context(config: RolloutConfig, index: int, scene: dict):
    """(context, changed): the scene of episode `index`, kept in `scene` between episodes."""
    from datagen.episode import SceneContext
    from datagen.world import scenegen

    key = (scene_seed(config, index), config.radius_m[1])
    changed = scene.get("key") != key
    if changed:
        spec = scenegen.generate(key[0], max_radius=max(0.3, config.radius_m[1]))
        scene.update(key=key, ctx=SceneContext.build(spec))
    return scene["ctx"], changed


def _plan_inline(config: RolloutConfig, episodes: range):
    scene: dict = {}
    for index in episodes:
        ctx, _ = _scene_context(config, index, scene)
        yield (ctx.spec, *plan_one(config, ctx, index))


class _Planner:
    """One daemon helper process per rendering process; it plans episodes in order."""

    _current: "_Planner | None" = None

    def __init__(self):
        ctx = mp.get_context("spawn")
        self.inbox, self.outbox = ctx.Queue(), ctx.Queue()
        self.proc = ctx.Process(target=_planner_main, args=(self.inbox, self.outbox), daemon=True, name="planner")
        self.proc.start()
        self.queued: set[tuple[str, int]] = set()  # (config hash, episode) asked for, not yet read

    @classmethod
    def get(cls) -> "_Planner":
        if cls._current is None or not cls._current.proc.is_alive():
            cls._current = cls()
        return cls._current

    @classmethod
    def close(cls) -> None:
        p, cls._current = cls._current, None
        if p is not None:
            p.inbox.put(None)
            p.proc.join(timeout=5)
            if p.proc.is_alive():
                p.proc.terminate()

    def _ask(self, config: RolloutConfig, episodes: range) -> None:
        for index in episodes:
            if (config.config_hash, index) not in self.queued:
                self.queued.add((config.config_hash, index))
                self.inbox.put((config, index, index == episodes.start))

    def plan(self, config: RolloutConfig, episodes: range, ahead: range | None = None):
        self._ask(config, episodes)
        if ahead is not None:
            self._ask(config, ahead)
        for index in episodes:
            while True:  # answers come in the order asked; skip any nobody reads any more
                try:
                    item = self.outbox.get(timeout=1.0)
                except queue.Empty:
                    if not self.proc.is_alive():
                        raise RuntimeError(f"the planner process died (exit code {self.proc.exitcode})") from None
                    continue
                if isinstance(item, BaseException):
                    raise item
                key, result = item
                self.queued.discard(key)
                if key == (config.config_hash, index):
                    break
            yield result


def close_planner() -> None:
    _Planner.close()


def _planner_main(inbox, outbox) -> None:
    """The planner process: keeps the current scene's context between episodes."""
    scene: dict = {}
    while (job := inbox.get()) is not None:
        config, index, first = job
        try:
            ctx, changed = _scene_context(config, index, scene)
            outbox.put(((config.config_hash, index), (ctx.spec if changed or first else None,
                                                      *plan_one(config, ctx, index))))
        except Exception as e:  # handed to the renderer, raised there
            outbox.put(e)


def renderer_stack() -> dict:
    """What decides the pixels: same stack, same pixels."""
    import cv2
    import mujoco

    return {"mujoco": mujoco.__version__, "gl": os.environ.get("MUJOCO_GL", ""), "opencv": cv2.__version__,
            "python": platform.python_version(), "machine": platform.machine()}


# -- the run -----------------------------------------------------------------------------------
class OutputLock:
    """An exclusive flock on OUT/.datagen.lock for the life of a run."""

    def __init__(self, root: Path):
        self.path = layout.lock_file(root)
        self.fd = None

    def __enter__(self):
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(self.fd, 64, 0).decode(errors="replace").strip() or "?"
            os.close(self.fd)
            raise StoreError(f"another datagen run (pid {holder}) is writing to {self.path.parent}; "
                             "wait for it to finish or choose another --out") from None
        os.ftruncate(self.fd, 0)
        os.pwrite(self.fd, str(os.getpid()).encode(), 0)
        return self

    def __exit__(self, *exc):
        os.close(self.fd)


def prepare_output(root: Path) -> None:
    try:
        layout.shards_dir(root).mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"cannot create output directory {root}: {e.strerror}; choose another --out") from None
    if not os.access(root, os.W_OK):
        raise ConfigError(f"output directory {root} is not writable; choose another --out")


def shard_is_done(root: Path, config: RolloutConfig, shard: int) -> bool:
    """A shard counts as done only if its manifest parses, carries this config's hash and
    episode range, and every file it lists exists at its recorded size."""
    d = layout.shard_dir(root, shard_name(config, shard))
    try:
        m = json.loads((d / layout.SHARD_MANIFEST).read_text())
    except (OSError, ValueError):
        return False
    r = shard_episodes(config, shard)
    if m.get("config_hash") != config.config_hash or m.get("episodes_range") != [r.start, r.stop]:
        return False
    try:
        return all((d / f).stat().st_size == info["bytes"] for f, info in m["files"].items())
    except (OSError, KeyError, TypeError):
        return False


@dataclass
class RunReport:
    root: Path
    written: list[str]
    skipped: list[str]
    episodes: int
    frames: int
    samples: int
    dropped: dict
    seconds: float


def run(config: RolloutConfig, shards: int, root: Path, workers: int = 1, resume: bool = False,
        progress_bar: bool = True, command: str = "", executor: str = "local", address: str | None = None,
        on_progress=None) -> RunReport:
    """Make (or finish, with `resume`) `shards` shards of `config` under `root`, on the local
    process pool or (executor "ray") as Ray tasks: the same shard function either way.
    `on_progress(episodes, frames)` is called as episodes finish (benchmarks time it)."""
    if executor not in ("local", "ray"):
        raise ConfigError(f"unknown executor {executor!r}; use local or ray")
    if not 1 <= shards <= MAX_SHARDS:
        raise ConfigError(f"--shards must be 1-{MAX_SHARDS:,d}, got {shards}")
    if not 1 <= workers <= MAX_WORKERS:
        raise ConfigError(f"--workers must be 1-{MAX_WORKERS}, got {workers}")
    root = Path(root)
    prepare_output(root)
    t0 = time.perf_counter()
    alone = workers == 1 and usable_cores() == 1  # no spare core for a planner process
    with OutputLock(root):
        if workers == 1 and not alone:
            _Planner.get()  # spawn the planner now: its start-up overlaps the checks below
        try:
            _clear_temp(root)
            todo, skipped = [], []
            for k in range(shards):
                done = shard_is_done(root, config, k)
                if done and not resume:
                    raise StoreError(f"{root} already holds shard {shard_name(config, k)} of this config; "
                                     "pass --resume to finish that run, or choose another --out")
                (skipped if done else todo).append(k)
            _record_run(root, config, command)
            for k in skipped:  # a resumed shard may have landed before its manifest entry
                _record_shard(root, json.loads((layout.shard_dir(root, shard_name(config, k)) / layout.SHARD_MANIFEST).read_text()))
        except BaseException:
            close_planner()
            raise
        bar = _bar(len(todo) * config.episodes_per_shard, progress_bar)
        frames_done = [0]

        def tick(episodes: int, frames: int) -> None:
            frames_done[0] += frames
            bar.update(episodes)
            dt = max(time.perf_counter() - t0, 1e-9)
            bar.set_postfix_str(f"{frames_done[0] / dt:.0f} frames/s", refresh=False)
            if on_progress is not None:
                on_progress(episodes, frames)

        manifests = []
        try:
            if executor == "ray":
                manifests = _run_ray(config, todo, root, address, tick)
            elif workers == 1 or len(todo) <= 1:
                for k, then in zip(todo, todo[1:] + [None]):
                    m = run_shard(config, k, root, tick, plan_inline=alone, then=then)
                    _record_shard(root, m)
                    manifests.append(m)
            else:
                manifests = _run_pool(config, todo, root, workers, tick)
        except BaseException:
            close_planner()
            _clear_temp(root)  # half-written shards of this run: only whole shards stay
            _reconcile(root, config, shards)  # and every whole one is in the dataset manifest
            raise
        finally:
            bar.close()
            close_planner()
    totals = {"episodes": 0, "frames": 0, "samples": 0}
    dropped = {"expert_failed": 0, "unsampled": 0}
    for m in manifests:
        for key in totals:
            totals[key] += m["counts"][key]
        for key, n in m["counts"]["dropped"].items():
            dropped[key] = dropped.get(key, 0) + n
    return RunReport(root, [m["shard"] for m in manifests], [str(shard_name(config, k)) for k in skipped],
                     totals["episodes"], totals["frames"], totals["samples"], dropped, time.perf_counter() - t0)


def _reconcile(root: Path, config: RolloutConfig, shards: int) -> None:
    """Record shards that landed on disk while the run was being stopped (a worker renamed
    its shard into place before the driver could record it)."""
    listed = load_dataset_manifest(root).get("shards", {})
    for k in range(shards):
        name = str(shard_name(config, k))
        if name not in listed and shard_is_done(root, config, k):
            _record_shard(root, json.loads((layout.shard_dir(root, name) / layout.SHARD_MANIFEST).read_text()))


def _bar(total: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, unit="ep", desc="episodes", disable=not enabled, file=sys.stderr, dynamic_ncols=True)


def _clear_temp(root: Path) -> None:
    """Temp shards of dead runs (we hold the lock, so nobody is writing them)."""
    for d in layout.shards_dir(root).glob(f"{layout.TMP_PREFIX}*"):
        shutil.rmtree(d, ignore_errors=True)


def load_dataset_manifest(root: Path) -> dict:
    path = layout.dataset_manifest(root)
    if not path.exists():
        return {"schema_version": layout.SCHEMA_VERSION, "runs": [], "shards": {}}
    try:
        return json.loads(path.read_text())
    except ValueError:
        raise StoreError(f"{path} is not valid JSON; run `datagen validate {root}` to inspect the dataset") from None


def _record_run(root: Path, config: RolloutConfig, command: str) -> None:
    m = load_dataset_manifest(root)
    entry = {"config": config.to_dict(), "config_hash": config.config_hash, "command": command,
             "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    if not any(r.get("config_hash") == config.config_hash for r in m["runs"]):
        m["runs"].append(entry)
    else:
        for r in m["runs"]:
            if r.get("config_hash") == config.config_hash:
                r.setdefault("resumed_utc", []).append(entry["started_utc"])
    write_json_atomic(layout.dataset_manifest(root), m)


def _record_shard(root: Path, manifest: dict) -> None:
    from datagen.store.sha import file_sha256

    m = load_dataset_manifest(root)
    d = layout.shard_dir(root, manifest["shard"])
    m["shards"][manifest["shard"]] = {
        "config_hash": manifest["config_hash"], "task": manifest["task"], "source": manifest["source"],
        "split": manifest["split"], "shard_index": manifest["shard_index"], "counts": manifest["counts"],
        "manifest_sha256": file_sha256(d / layout.SHARD_MANIFEST),
    }
    write_json_atomic(layout.dataset_manifest(root), m)


# -- the process pool --------------------------------------------------------------------------
_QUEUE = None
_INLINE = False


def _init_worker(q, inline: bool) -> None:
    global _QUEUE, _INLINE
    _QUEUE, _INLINE = q, inline
    os.environ["LP_NUM_THREADS"] = "0"
    os.environ.setdefault("MUJOCO_GL", "egl")



def _worker_tick(episodes: int, frames: int) -> None:
    _QUEUE.put((episodes, frames))


def _worker_shard(config: RolloutConfig, shard: int, root: str) -> dict:
    return run_shard(config, shard, Path(root), _worker_tick, plan_inline=_INLINE)





def _run_pool(config, todo, root: Path, workers: int, tick) -> list[dict]:
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    manifests = []
    n = min(workers, len(todo))
    inline = n >= usable_cores()  # every core renders: no planner processes beside them
    with ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_init_worker,
                             initargs=(q, inline)) as pool:
        pending = {pool.submit(_worker_shard, config, k, str(root)) for k in todo}
        try:
            while pending:
                done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                _drain(q, tick)
                for fut in done:
                    try:
                        m = fut.result()
                    except BrokenProcessPool:
                        raise StoreError(f"a worker process died (killed, or out of memory) after {len(manifests)} "
                                         f"of {len(todo)} shards; every finished shard is kept: rerun with --resume"
                                         ) from None
                    _record_shard(root, m)
                    manifests.append(m)
            _drain(q, tick)
        except BaseException:
            for fut in pending:
                fut.cancel()
            for proc in list(getattr(pool, "_processes", {}).values()):  # stop now, not after their shards
                proc.terminate()
            raise
    return sorted(manifests, key=lambda m: m["shard_index"])


# -- Ray --------------------------------------------------------------------------------------
_WORKER_ENV = {"LP_NUM_THREADS": "0", "MUJOCO_GL": "egl"}


def _ray_shard(config: RolloutConfig, shard: int, root: str) -> dict:
    """One shard as a Ray task: the worker process renders (its own EGL context), writes the
    shard straight into the output directory, and returns its manifest."""
    os.environ.update({k: os.environ.get(k, v) for k, v in _WORKER_ENV.items()})
    return run_shard(config, shard, Path(root), plan_inline=True)  # a task holds one CPU


def _run_ray(config, todo, root: Path, address: str | None, tick) -> list[dict]:
    try:
        import ray
    except ImportError:
        raise ConfigError("--executor ray needs Ray: pip install 'datagen[ray]' (or use --executor local)") from None
    started = not ray.is_initialized()
    if started:
        try:
            ray.init(address=address, num_cpus=None if address else usable_cores(), include_dashboard=False,
                     log_to_driver=False, runtime_env={"env_vars": _WORKER_ENV}, logging_level="ERROR")
        except (ConnectionError, ValueError, RuntimeError) as e:
            raise ConfigError(f"cannot reach Ray at {address or 'a new local cluster'}: {e}") from None
    task = ray.remote(num_cpus=1, max_retries=2)(_ray_shard)  # one renderer per task; retried if a node dies
    pending = [task.remote(config, k, str(root)) for k in todo]
    manifests = []
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1, timeout=1.0)
            for ref in done:
                m = ray.get(ref)
                _record_shard(root, m)
                manifests.append(m)
                tick(config.episodes_per_shard, m["counts"]["frames"])
    except BaseException:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
    finally:
        if started:
            ray.shutdown()
    return sorted(manifests, key=lambda m: m["shard_index"])


def _drain(q, tick) -> None:
    while True:
        try:
            episodes, frames = q.get_nowait()
        except queue.Empty:
            return
        tick(episodes, frames)
