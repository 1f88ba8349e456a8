"""``report=thesis``: the chapter 3, 4 and 5 results pages from one folder of run dirs.

Layout read below ``sweep_dir`` (each a Hydra multirun or run dir; a missing folder gives a page that
says which command fills it):
``chapter3/synergy`` (synergy models), ``chapter3/regrasp`` (regrasp runs),
``chapter4`` (force runs), ``chapter5`` (sampler and heuristic runs), ``chapter6`` (tog runs: the
``benchmark=chapter6`` benchmark). A page's figures go into a folder named after it, next to it.
"""

from __future__ import annotations

from pathlib import Path

from tensorsyn.control.results import thesis_parts as chapter4_parts
from tensorsyn.data import bundled_dataset_path, load_dataset, schema, summarize
from tensorsyn.hands import HandSpec
from tensorsyn.regrasp.report import thesis_parts as regrasp_parts
from tensorsyn.rl.report import thesis_parts as chapter6_parts
from tensorsyn.results_page import Departure, PagePart, write_page
from tensorsyn.sampling.report import thesis_parts as chapter5_parts
from tensorsyn.synergy.report import dataset_spread, thesis_parts as synergy_parts


def dataset_part(hand: HandSpec) -> PagePart:
    """The bundled dataset every chapter trains on: counts per type x object, the spread of the
    verified grasps and the start-penetration bound, read from the dataset itself."""
    td, manifest = load_dataset(bundled_dataset_path(hand.name), hand)
    verified = td[td[schema.VERIFIED]]
    _, spread = dataset_spread(verified, hand, hand.grasp_type_names)
    tables = [("Grasps per type and object (all physics-checked candidates)", f"```\n{summarize(td, manifest)}\n```"),
              ("Spread of the verified grasps", spread)]
    if schema.START_PENETRATION in td.keys():
        depth = 1000 * td[schema.START_PENETRATION]
        bound = 1000 * manifest["synthesis"]["verify"]["max_penetration"]
        tables.append(("Start-state penetration (hand-hand or hand-object)",
                       f"deepest {depth.max():.1f} mm, median {depth.median():.1f} mm over {len(td)} grasps; "
                       f"bound {bound:.0f} mm ({int((depth > bound).sum())} above it)"))
    return PagePart(f"The bundled dataset ({hand.name}, {manifest['generator_version']})", tables=tables,
                    commands=["python launchers/datagen.py use_bundled=true   # summary and spread",
                              "python launchers/datagen.py write_bundled=true   # regenerate it (resumable)"],
                    departures=[Departure("3.2.1", "438 teleoperated grasps of a real Shadow hand (data glove)",
                                          f"{int(td[schema.VERIFIED].sum())} synthetic grasps, IK + MuJoCo-verified "
                                          "(hold and six load directions)", "",
                                          "not answerable here: no teleoperated data")])

PAGES = {
    "chapter3": ("Chapter 3: postural synergies and in-hand regrasping",
                 "Table 3.1 (smoothness), Figure 3.5 (reconstruction error against latent dimension), Figure 3.7 "
                 "(regrasp success against smoothness), on the bundled synthetic Shadow-hand dataset and MuJoCo regrasps.",
                 lambda d, grids, hand, figures: [dataset_part(hand), *synergy_parts(d / "chapter3" / "synergy", grids),
                                                  *regrasp_parts(d / "chapter3" / "regrasp", grids)]),
    "chapter4": ("Chapter 4: tactile grasp-size control",
                 "The five experiments, the ten-prop table and the mass growth, in MuJoCo with the Shadow hand.",
                 lambda d, grids, hand, figures: chapter4_parts(d / "chapter4")),
    "chapter5": ("Chapter 5: cascaded 6-DoF grasp sampling",
                 "Tables 5.2, 5.3 and 5.5 and the heuristic, every method under one evaluation protocol.",
                 lambda d, grids, hand, figures: chapter5_parts(d / "chapter5")),
    "chapter6": ("Chapter 6: task-oriented grasping with PPO in the synergy space",
                 "Tables 6.1-6.4 and Figures 6.6-6.9: a dexterous hand on a floating 6-DoF palm in MuJoCo, three tools, "
                 "PPO in the joint, PCA and VAE action spaces (the departures table names the hand).",
                 lambda d, grids, hand, figures: chapter6_parts(d / "chapter6", figures)),
}


def write_report(sweep_dir: Path, hand: HandSpec, out_dir: str | Path = "docs/results", smoothness_grids=(5, 15, 25),
                 chapters=tuple(PAGES)) -> dict[str, Path]:
    unknown = sorted(set(chapters) - set(PAGES))
    if unknown:
        raise ValueError(f"report.chapters: unknown {unknown}; expected some of {list(PAGES)}")
    out = {}
    for name in chapters:
        title, intro, parts = PAGES[name]
        out[name] = write_page(Path(out_dir) / f"{name}.md", title, intro, parts(Path(sweep_dir), tuple(smoothness_grids), hand,
                                                                               Path(out_dir) / name))
    return out
