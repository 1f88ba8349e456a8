"""``report=thesis``: the chapter 3, 4 and 5 results pages from one folder of run dirs.

Layout read below ``sweep_dir`` (each a Hydra multirun or run dir; a missing folder gives a page that
says which command fills it):
``chapter3/synergy`` (synergy models), ``chapter3/regrasp`` (regrasp runs),
``chapter4`` (force runs), ``chapter5`` (sampler and heuristic runs).
"""

from __future__ import annotations

from pathlib import Path

from tensorsyn.control.results import thesis_parts as chapter4_parts
from tensorsyn.regrasp.report import thesis_parts as regrasp_parts
from tensorsyn.results_page import write_page
from tensorsyn.sampling.report import thesis_parts as chapter5_parts
from tensorsyn.synergy.report import thesis_parts as synergy_parts

PAGES = {
    "chapter3": ("Chapter 3: postural synergies and in-hand regrasping",
                 "Table 3.1 (smoothness), Figure 3.5 (reconstruction error against latent dimension), Figure 3.7 "
                 "(regrasp success against smoothness), on the bundled synthetic Shadow-hand dataset and MuJoCo regrasps.",
                 lambda d, grids: [*synergy_parts(d / "chapter3" / "synergy", grids),
                                   *regrasp_parts(d / "chapter3" / "regrasp", grids)]),
    "chapter4": ("Chapter 4: tactile grasp-size control",
                 "The five experiments, the ten-prop table and the mass growth, in MuJoCo with the Shadow hand.",
                 lambda d, grids: chapter4_parts(d / "chapter4")),
    "chapter5": ("Chapter 5: cascaded 6-DoF grasp sampling",
                 "Tables 5.2, 5.3 and 5.5 and the heuristic, every method under one evaluation protocol.",
                 lambda d, grids: chapter5_parts(d / "chapter5")),
}


def write_report(sweep_dir: Path, out_dir: str | Path = "docs/results", smoothness_grids=(5, 15, 25),
                 chapters=tuple(PAGES)) -> dict[str, Path]:
    unknown = sorted(set(chapters) - set(PAGES))
    if unknown:
        raise ValueError(f"report.chapters: unknown {unknown}; expected some of {list(PAGES)}")
    out = {}
    for name in chapters:
        title, intro, parts = PAGES[name]
        out[name] = write_page(Path(out_dir) / f"{name}.md", title, intro, parts(Path(sweep_dir), tuple(smoothness_grids)))
    return out
