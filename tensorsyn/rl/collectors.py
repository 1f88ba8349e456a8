"""Collectors that train() takes (``conf/collector/``): every core of one machine, or a Ray cluster.

:func:`process_collector` (``collector=process``) runs one worker process per core, each stepping
its own batched env of ``train.n_envs`` worlds, and hands the learner each worker's [n_envs, T]
rollout as it arrives (TorchRL's ``MultiAsyncCollector``): while PPO updates on one batch the other
workers go on collecting, so neither the env nor the update leaves a core idle. The price is policy
lag: a batch may have been collected by the policy of one or two updates before (PPO's ratio is to
the log-probabilities stored with the batch, so the clipped objective is still the right one).

:func:`ray_collector` (``collector=ray``) is TorchRL's Ray collection with two changes measured to
matter on a loaded machine: the policy weights travel through Ray's object store, queued as an actor
call before each worker's next rollout, instead of TorchRL's default torch.distributed group, whose
TCP store gives up after a fixed 60 s (a slow worker start on a loaded 2-core machine outlasted it:
``DistStoreError: wait timeout after 60000ms``); and a worker that dies is named in the error
(:class:`WorkerDied`: its index, Ray actor id, pid and node) instead of a store timeout.
"""

from __future__ import annotations

import os
from typing import Callable

from torchrl.collectors import Collector
from torchrl.collectors.weight_update import WeightUpdaterBase
from torchrl.weight_update import SharedMemWeightSyncScheme


def cores() -> int:
    """The CPU cores this process may run on."""
    return len(os.sched_getaffinity(0))


def process_collector(create_env_fn: Callable, policy, *, frames_per_batch: int, total_frames: int,
                      num_collectors: int | None = None) -> Collector:
    """``num_collectors`` worker processes (None: :func:`cores`), each with its own ``create_env_fn()``
    env of ``frames_per_batch / T`` worlds; one worker's batch per iteration, as it arrives."""
    n = cores() if num_collectors is None else int(num_collectors)
    if n < 1:
        raise ValueError(f"collector.num_collectors={num_collectors} must be >= 1 (null: one per core)")
    # num_threads=1: the learner's torch stays single-threaded beside the workers (TorchRL's default
    # would take the machine's threads minus the workers); atomic weights: a worker's policy changes
    # only at train()'s update_policy_weights_(), never in the middle of an update's optimiser steps
    return Collector(create_env_fn, policy, backend="process", num_collectors=n, sync=False,
                     frames_per_batch=frames_per_batch, total_frames=total_frames, num_threads=1,
                     weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)})


class WorkerDied(RuntimeError):
    """A Ray collection worker died; the message names it."""


class _ObjectStoreWeights(WeightUpdaterBase):
    """The learner's policy weights to every Ray worker: one ``ray.put`` per update, then an actor
    call per worker, which Ray runs before that worker's next rollout (calls from one caller run in
    order). Nothing waits on a fixed timeout; a dead worker surfaces at its next rollout."""

    def _get_server_weights(self):
        import ray

        return ray.put(self.collector.policy_weights.data)

    def _maybe_map_weights(self, server_weights):
        return server_weights  # an object-store reference, resolved by Ray in each worker

    def all_worker_ids(self) -> list[int]:
        return list(range(len(self.collector.remote_collectors)))

    def _sync_weights_with_worker(self, *, worker_id: int, server_weights) -> None:
        self.collector.remote_collectors[worker_id].update_policy_weights_.remote(policy_weights=server_weights)


def _named_ray_collector_class():
    """RayCollector whose iteration names a dead worker (built on first use: ray is an optional extra)."""
    import ray
    from torchrl.collectors.distributed import RayCollector

    class NamedWorkerRayCollector(RayCollector):
        def iterator(self):
            try:
                yield from super().iterator()
            except ray.exceptions.RayActorError as e:
                raise WorkerDied(self._describe(e)) from e

        def _describe(self, error) -> str:
            dead = getattr(error, "actor_id", None)
            ids = [c._actor_id.hex() for c in self.remote_collectors]
            n = len(ids)
            if dead in ids:
                i = ids.index(dead)
                pid, node = self.worker_processes[i]
                return (f"Ray collection worker {i} of {n} (actor {dead}, pid {pid}, node {node}) died during collection; "
                        f"the run stops (train.resume=true continues from checkpoint_last.pt). Ray: {error}")
            return f"a Ray collection worker died (actor {dead}, not one of this collector's {n}: {ids}). Ray: {error}"

    return NamedWorkerRayCollector


def ray_collector(create_env_fn: Callable, policy, *, frames_per_batch: int, total_frames: int, address: str | None,
                  num_collectors: int, cpus_per_collector: float, memory_per_collector: float, sync: bool,
                  local_cpus: int | None = None, worker_start_timeout_s: int = 600):
    """TorchRL's Ray collection (``collector=ray``): ``num_collectors`` remote workers, each with its own
    batch of environments, policy weights sent from here after every update (through the object
    store, see the module docstring). With ``sync`` the workers share ``frames_per_batch`` (each rolls
    its envs for a share of the steps) and train() gets them stacked.

    ``address`` None starts a local Ray cluster in this process (``local_cpus`` CPUs; None: all;
    ``worker_start_timeout_s``: how long Ray waits for a worker process to register, sized for a
    loaded machine); ``auto`` or ``ray://head:10001`` joins a running one (docs/cluster.md).
    The collector's ``worker_processes`` lists each worker's (pid, node address).
    """
    import ray

    init = {"address": address, "ignore_reinit_error": True, "include_dashboard": False, "log_to_driver": False}
    if address is None:
        init.update({"num_cpus": local_cpus, "object_store_memory": 200 * 1024**2,
                     "_system_config": {"worker_register_timeout_seconds": int(worker_start_timeout_s)}})
    coll = _named_ray_collector_class()(
        create_env_fn, policy, num_collectors=num_collectors, sync=sync, frames_per_batch=frames_per_batch,
        total_frames=total_frames, ray_init_config=init, weight_updater=_ObjectStoreWeights(),
        remote_configs={"num_cpus": cpus_per_collector, "num_gpus": 0, "memory": memory_per_collector})
    # waits for every worker to be up (no fixed timeout: a loaded machine starts them slowly)
    coll.worker_processes = ray.get([c.__ray_call__.remote(lambda self: (os.getpid(), ray.util.get_node_ip_address()))
                                     for c in coll.remote_collectors])
    return coll


__all__ = ["process_collector", "ray_collector", "WorkerDied", "cores"]
