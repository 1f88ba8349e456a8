"""Sharded grasp generation: a killed run resumes from its completed shards without redoing them; a
truncated or corrupted shard is found, named and regenerated; a merge is all shards or nothing."""

import pytest

from tensorsyn.data import bundled_dataset_path, dataset_fingerprint, load_dataset, schema
from tensorsyn.data import DatasetError
from tensorsyn.data.shards import ShardDir
from tensorsyn.sampling.generation import GenerationConfig, generate, merge_shards
from tensorsyn.sampling.keys import OBJECT_TYPE

TINY = dict(grasp_types=["tip_pinch", "tripod"], objects=["ball_medium"], per_cell=4, shard_size=2,
            prior=dict(epochs=5), execution=dict(close_time=0.1, shake_time=0.1, hold_time=0.2, timestep=0.004,
                                                  segment_time=0.1, nthread=1))


class Killed(Exception):
    pass


@pytest.fixture(scope="module")
def prior_data(shadow):
    return load_dataset(bundled_dataset_path(shadow.name), shadow)[0]


def _run(shadow, objs, physics, prior_data, out, **kw):
    return generate(shadow, objs, physics, GenerationConfig(**TINY), prior_data, out, seed=7, progress=False, **kw)


def test_resume_after_kill_matches_uninterrupted_run(tmp_path, shadow, thesis_objects, grasp_physics, prior_data, one_thread):
    full = tmp_path / "full"
    _run(shadow, thesis_objects, grasp_physics, prior_data, full)
    reference, _ = load_dataset(merge_shards(shadow, full, full / "dataset")[0], shadow)
    assert len(reference) == 8 and reference[schema.POSTURE].shape[-1] == shadow.n_joints
    assert reference[OBJECT_TYPE].shape[-1] == 1  # one-hot over the generation's objects

    out = tmp_path / "killed"
    calls = []

    def die_after_two(shard):
        calls.append(shard.name)
        if len(calls) == 2:
            raise Killed

    with pytest.raises(Killed):
        _run(shadow, thesis_objects, grasp_physics, prior_data, out, on_shard=die_after_two)
    store = ShardDir(out)
    names = store.identity["shards"]
    assert sorted(store.done(names)) == sorted(calls)
    # A kill during a shard write leaves at most a temp file, which is not a shard.
    (out / "shards" / ".x__y__00000.pt.123.tmp").write_bytes(b"partial")
    before = {n: store.path(n).stat().st_mtime_ns for n in store.done(names)}
    resumed = []
    stats = _run(shadow, thesis_objects, grasp_physics, prior_data, out, on_shard=lambda s: resumed.append(s.name))
    assert stats["shards_skipped"] == 2 and len(resumed) == 2 and not set(resumed) & set(calls)
    assert all(store.path(n).stat().st_mtime_ns == t for n, t in before.items())  # not redone
    merged, _ = load_dataset(merge_shards(shadow, out, out / "dataset")[0], shadow)
    assert dataset_fingerprint(merged) == dataset_fingerprint(reference)


def test_split_over_jobs_and_config_mismatch(tmp_path, shadow, thesis_objects, grasp_physics, prior_data, one_thread):
    out = tmp_path / "split"
    a = _run(shadow, thesis_objects, grasp_physics, prior_data, out, shard_index=0, num_shards=2)
    b = _run(shadow, thesis_objects, grasp_physics, prior_data, out, shard_index=1, num_shards=2)
    store = ShardDir(out)
    assert a["shards_this_job"] == b["shards_this_job"] == 2 and len(store.done(store.identity["shards"])) == 4
    bad = GenerationConfig(**{**TINY, "per_cell": 6})
    with pytest.raises(ValueError, match=r"different run \(differs in \['per_cell', 'shards'\]\)"):
        generate(shadow, thesis_objects, grasp_physics, bad, prior_data, out, seed=7, progress=False)
    with pytest.raises(ValueError, match=r"differs in \['prior_data'\]"):  # the prior's data changed
        _run(shadow, thesis_objects, grasp_physics, prior_data[1:], out)
    # Thread counts are not part of the run's identity: another nthread resumes the same folder.
    threads = GenerationConfig(**{**TINY, "execution": {**TINY["execution"], "nthread": 2}})
    stats = generate(shadow, thesis_objects, grasp_physics, threads, prior_data, out, seed=7, progress=False)
    assert stats["shards_skipped"] == 4


def test_damaged_shards_are_named_and_regenerated(tmp_path, shadow, thesis_objects, grasp_physics, prior_data,
                                                  one_thread, caplog):
    out = tmp_path / "gen"
    _run(shadow, thesis_objects, grasp_physics, prior_data, out)
    good = merge_shards(shadow, out, out / "dataset")[0]
    reference, _ = load_dataset(good, shadow)
    store = ShardDir(out)
    truncated, flipped = store.identity["shards"][:2]
    blob = store.path(truncated).read_bytes()
    store.path(truncated).write_bytes(blob[: len(blob) // 2])
    blob = bytearray(store.path(flipped).read_bytes())
    blob[len(blob) // 2] ^= 0x01  # one flipped bit inside the shard: same size, still a zip
    store.path(flipped).write_bytes(bytes(blob))
    # The merge refuses, naming both, and leaves the merged dataset as it was.
    with pytest.raises(DatasetError, match=rf"2 of 4 shards are not complete: {truncated}.pt \(truncated.*{flipped}.pt "
                                           r"\(corrupted"):
        merge_shards(shadow, out, out / "dataset")
    assert dataset_fingerprint(load_dataset(good, shadow)[0]) == dataset_fingerprint(reference)
    # Resume finds them, says so in one line each, and regenerates them identically.
    redone = []
    with caplog.at_level("WARNING", logger="tensorsyn.data.shards"):
        stats = _run(shadow, thesis_objects, grasp_physics, prior_data, out, on_shard=lambda s: redone.append(s.name))
    assert sorted(redone) == sorted([truncated, flipped]) and stats["shards_skipped"] == 2
    lines = [r.getMessage() for r in caplog.records]
    assert any(truncated in m and "truncated" in m for m in lines) and any(flipped in m and "corrupted" in m for m in lines)
    merged, _ = load_dataset(merge_shards(shadow, out, out / "dataset")[0], shadow)
    assert dataset_fingerprint(merged) == dataset_fingerprint(reference)


def test_unknown_grasp_type_in_generation(tmp_path, shadow, thesis_objects, grasp_physics, prior_data):
    cfg = GenerationConfig(**{**TINY, "grasp_types": ["tripod", "pinch_of_salt"]})
    with pytest.raises(ValueError, match=r"unknown \['pinch_of_salt'\]"):
        generate(shadow, thesis_objects, grasp_physics, cfg, prior_data, tmp_path, seed=0, progress=False)


@pytest.mark.parametrize("scale,per_cell,shard_size,eval_per_cell", [("default", 48, 48, 12), ("medium", 500, 100, 40),
                                                                      ("paper", 5000, 250, 500)])
def test_scale_picks_the_chapter5_sizes(scale, per_cell, shard_size, eval_per_cell):
    """`scale=` is the config group TOG uses too (conf/scale); for graspgen and the sampler it picks
    the generated grasps per cell, the shard size and the sampled grasps evaluated per cell."""
    from hydra import compose, initialize_config_dir
    from hydra.utils import instantiate

    from tests.conftest import CONF

    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        gen = compose("graspgen", overrides=[f"scale={scale}"])
        sampler = compose("sampler", overrides=[f"scale={scale}"])
    config = instantiate(gen.generation)
    assert (config.per_cell, config.shard_size) == (per_cell, shard_size)
    assert sampler.generation.per_cell == per_cell and sampler.eval_per_cell == eval_per_cell
