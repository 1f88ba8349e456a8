"""Generate the precision-grasp dataset in physics (or load the bundled one) and print its summary."""

from __future__ import annotations

import time

from hydra.utils import instantiate
from omegaconf import DictConfig

from tensorsyn.cli import hydra_main
from tensorsyn.data import (bundled_dataset_path, dataset_fingerprint, load_dataset, save_dataset, schema, summarize,
                            write_grasps_csv)
from tensorsyn.data.shards import ShardDir, identity_dir
from tensorsyn.data.synthesizer import dataset_manifest, format_report, synthesis_identity, synthesis_metrics, synthesize
from tensorsyn.data.yields import write_yield_csv
from tensorsyn.runs import start_run
from tensorsyn.synergy.report import write_dataset_spread


@hydra_main("datagen")
def main(cfg: DictConfig) -> None:
    with start_run(cfg, name="datagen") as run:
        hand = instantiate(cfg.hand)
        if cfg.use_bundled:
            td, manifest = load_dataset(bundled_dataset_path(hand.name), hand)
            print(summarize(td, manifest), write_dataset_spread(td, hand, run.dir), sep="\n\n")
            if cfg.export_csv:  # the verified grasps in the user-grasp CSV format (tensorsyn/data/loaders.py)
                print(f"exported: {write_grasps_csv(td[td[schema.VERIFIED]], cfg.export_csv, hand)}")
            run.finish({"bundled": str(bundled_dataset_path(hand.name))}, manifest)
            return
        objects, physics, config = instantiate(cfg.objects), instantiate(cfg.physics), instantiate(cfg.dataset)
        identity = synthesis_identity(hand, objects, physics, config, run.seed)
        checkpoint = ShardDir(identity_dir(cfg.shards_root, identity, f"seed{run.seed}"), identity)
        print(config.tolerances(hand).describe())
        start = time.perf_counter()  # a killed run resumes from the checkpoint folder of the same config
        td, report = synthesize(hand, objects, physics, config, seed=run.seed, progress=cfg.progress, checkpoint=checkpoint)
        metrics = {**synthesis_metrics(report), "seconds": time.perf_counter() - start}
        write_yield_csv(report.cells, run.dir / "yield.csv")
        manifest = dataset_manifest(hand, objects, physics, config, run.seed, report)
        out = save_dataset(td, run.dir / "dataset", manifest)
        print(summarize(td, load_dataset(out, hand)[1]), format_report(report), write_dataset_spread(td, hand, run.dir), sep="\n")
        if cfg.check_bundled:
            metrics["matches_bundled"] = dataset_fingerprint(load_dataset(bundled_dataset_path(hand.name), hand)[0]) \
                == dataset_fingerprint(td)
            print(f"bit-for-bit equal to the bundled dataset: {metrics['matches_bundled']}")
        if cfg.write_bundled:
            print(f"installed as bundled dataset: {save_dataset(td, bundled_dataset_path(hand.name, must_exist=False), manifest)}")
        run.finish({"dataset": str(out), "checkpoint": str(checkpoint.dir), **metrics}, manifest)
    print(f"generated in {metrics['seconds']:.1f} s\ndataset: {out}")


if __name__ == "__main__":
    main()
