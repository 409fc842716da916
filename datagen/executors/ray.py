"""Shards as Ray tasks: each worker renders with its own EGL context, writes its shard
straight into the output directory (a shared file system on a cluster) and returns the
manifest; the driver records it. Needs `pip install 'datagen[ray]'`."""

from __future__ import annotations

import os
from pathlib import Path

from datagen.config import RolloutConfig
from datagen.errors import ConfigError
from datagen.executors.base import WORKER_ENV, Executor, usable_cores
from datagen.shard import run_shard
from datagen.store.manifest import ShardManifest
from datagen.tasks import load_plugins, plugin_modules


def _ray_shard(config: RolloutConfig, shard: int, root: str, episodes: range, plugins) -> ShardManifest:
    os.environ.update({k: os.environ.get(k, v) for k, v in WORKER_ENV.items()})
    load_plugins(plugins)
    return run_shard(config, shard, Path(root), plan_inline=True, episodes=episodes)  # a task holds one CPU


class RayExecutor(Executor):
    def __init__(self, config, root, tick, address: str | None = None):
        super().__init__(config, root, tick)
        self.address = address

    def run(self, todo: list[tuple[int, range]]) -> list[ShardManifest]:
        try:
            import ray  # an optional extra
        except ImportError:
            raise ConfigError("--executor ray needs Ray: pip install 'datagen[ray]' (or use --executor local)") from None
        started = not ray.is_initialized()
        if started:
            try:
                ray.init(address=self.address, num_cpus=None if self.address else usable_cores(),
                         include_dashboard=False, log_to_driver=False, runtime_env={"env_vars": WORKER_ENV},
                         logging_level="ERROR")
            except (ConnectionError, ValueError, RuntimeError) as e:
                raise ConfigError(f"cannot reach Ray at {self.address or 'a new local cluster'}: {e}") from None
        task = ray.remote(num_cpus=1, max_retries=2)(_ray_shard)  # one renderer per task; retried if a node dies
        pending = [task.remote(self.config, k, str(self.root), r, plugin_modules()) for k, r in todo]
        manifests = []
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1, timeout=1.0)
                for ref in done:
                    m = ray.get(ref)
                    self.record(m)
                    manifests.append(m)
                    self.tick(m.episodes_range[1] - m.episodes_range[0], m.counts["frames"])
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
        finally:
            if started:
                ray.shutdown()
        return sorted(manifests, key=lambda m: m.shard_index)
