"""Generate the precision-grasp dataset in physics (or load the bundled one) and print its summary."""

from __future__ import annotations

import time
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from omegaconf import DictConfig

from tensorsyn.data import bundled_dataset_path, dataset_fingerprint, load_dataset, save_dataset, summarize
from tensorsyn.data.synthesizer import dataset_manifest, format_report, synthesize
from tensorsyn.logging import build_logger
from tensorsyn.runs import write_run_record


@hydra.main(config_path="../conf", config_name="datagen", version_base="1.3")
def main(cfg: DictConfig) -> None:
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    hand = instantiate(cfg.hand)
    if cfg.use_bundled:
        td, manifest = load_dataset(bundled_dataset_path(hand.name), hand)
        print(summarize(td, manifest))
        write_run_record(run_dir, cfg, manifest, metrics={})
        print(f"bundled dataset: {bundled_dataset_path(hand.name)}\nrun dir: {run_dir}")
        return
    objects, physics, config = instantiate(cfg.objects), instantiate(cfg.physics), instantiate(cfg.dataset)
    logger = build_logger(cfg.logger, run_dir, "datagen")
    start = time.perf_counter()
    td, report = synthesize(hand, objects, physics, config, seed=cfg.seed, progress=cfg.progress)
    seconds = time.perf_counter() - start
    manifest = dataset_manifest(hand, objects, physics, config, cfg.seed, report)
    out = save_dataset(td, run_dir / "dataset", manifest)
    metrics = {"candidates": report.n_candidates, "verified": report.n_verified,
               "verified_fraction": report.n_verified / max(1, report.n_candidates), "seconds": seconds}
    for name, value in metrics.items():
        logger.log_scalar(f"datagen/{name}", value)
    print(summarize(td, load_dataset(out, hand)[1]))
    print(format_report(report))
    print(f"generated in {seconds:.1f} s")
    if cfg.check_bundled:
        bundled, _ = load_dataset(bundled_dataset_path(hand.name), hand)
        same = dataset_fingerprint(bundled) == dataset_fingerprint(td)
        metrics["matches_bundled"] = same
        print(f"bit-for-bit equal to the bundled dataset: {same}")
    if cfg.write_bundled:
        print(f"installed as bundled dataset: {save_dataset(td, bundled_dataset_path(hand.name, must_exist=False), manifest)}")
    write_run_record(run_dir, cfg, manifest, metrics)
    print(f"dataset: {out}\nrun dir: {run_dir}")


if __name__ == "__main__":
    main()
