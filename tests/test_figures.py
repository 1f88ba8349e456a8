"""Every figure type the library writes reads alone: a title, x and y labels on every axes with data, a
legend where an axes holds several labelled series, and no text outside the saved image. Each figure is
rendered on small synthetic inputs (no physics) and checked as it is saved."""

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import torch  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.text import Text  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402
from tensordict import TensorDict  # noqa: E402

from tensorsyn.control.plots import plot_signals  # noqa: E402
from tensorsyn.control.results import MASS_GROWTH, mass_plot  # noqa: E402
from tensorsyn.data import schema  # noqa: E402
from tensorsyn.objects import ObjectSpec  # noqa: E402
from tensorsyn.regrasp.report import box_plot, correlation_plot  # noqa: E402
from tensorsyn.rl.report import plot_curves, plot_seed_curves, plot_target_distances  # noqa: E402
from tensorsyn.sampling import report as sampling_report  # noqa: E402
from tensorsyn.sampling.figures import object_pose_figure, pose_figure  # noqa: E402
from tensorsyn.sampling.keys import OBJECT_TYPE  # noqa: E402
from tensorsyn.synergy import PCA  # noqa: E402
from tensorsyn.synergy.evaluation import decoded_grid, latent_scatter  # noqa: E402
from tensorsyn.synergy.report import reconstruction_plot  # noqa: E402
from tensorsyn.synergy.synthetic import synthetic_grasps  # noqa: E402

TOLERANCE = 1.0 / 72  # inches (one point): text extents are rounded to pixels


def _saved_canvas(fig, renderer, kwargs) -> Bbox:
    """The part of the figure savefig writes, in inches, as savefig computes it."""
    if kwargs.get("bbox_inches") == "tight":
        pad = kwargs.get("pad_inches", matplotlib.rcParams["savefig.pad_inches"])
        return fig.get_tightbbox(renderer).padded(pad)
    return Bbox.from_bounds(0, 0, *fig.get_size_inches())


def _drawn_texts(fig):
    """Non-empty visible texts, tick labels only where their tick lies inside the axis' view."""
    texts = [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()]
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis) + ((ax.zaxis,) if hasattr(ax, "zaxis") else ()):
            lo, hi = sorted(axis.get_view_interval())
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                if not lo - 1e-9 * (hi - lo) <= tick.get_loc() <= hi + 1e-9 * (hi - lo):
                    texts = [t for t in texts if t not in (tick.label1, tick.label2)]
    return texts


def _labelled(ax, which: str) -> bool:
    """``ax`` or an axes sharing its ``which`` axis (a stacked column, a twin) carries a label."""
    siblings = getattr(ax, f"get_shared_{which}_axes")().get_siblings(ax)
    return any(getattr(a, f"get_{which}label")().strip() for a in siblings)


def _check(fig, kwargs) -> None:
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    suptitle = fig.get_suptitle()
    titles = [suptitle] + [ax.get_title(loc) for ax in fig.axes for loc in ("left", "center", "right")]
    assert any(t.strip() for t in titles), "figure without a title"
    has_legend = bool(fig.legends) or any(ax.get_legend() is not None for ax in fig.axes)
    for ax in fig.axes:
        if not ax.has_data():
            continue
        name = ax.get_title() or suptitle
        assert _labelled(ax, "x") and _labelled(ax, "y"), f"{name!r}: an axes with data lacks an x or y label"
        if hasattr(ax, "get_zlabel"):
            assert ax.get_zlabel().strip(), f"{name!r}: a 3-D axes lacks its z label"
        series = [a for a in ax.lines + ax.collections + ax.patches if not (a.get_label() or "_").startswith("_")]
        assert len(series) < 2 or has_legend, f"{name!r}: {len(series)} labelled series and no legend"
    canvas = _saved_canvas(fig, renderer, kwargs)
    to_inches = fig.dpi_scale_trans.inverted()
    for text in _drawn_texts(fig):
        box = text.get_window_extent(renderer).transformed(to_inches)
        inside = (box.x0 >= canvas.x0 - TOLERANCE and box.y0 >= canvas.y0 - TOLERANCE
                  and box.x1 <= canvas.x1 + TOLERANCE and box.y1 <= canvas.y1 + TOLERANCE)
        assert inside, f"text {text.get_text()!r} at {box.bounds} lies outside the saved canvas {canvas.bounds}"


@pytest.fixture
def checked(monkeypatch):
    """Checks every figure as savefig writes it; yields the list of saved figures."""
    saved = []
    real = Figure.savefig

    def savefig(fig, fname, **kwargs):
        real(fig, fname, **kwargs)
        _check(fig, kwargs)
        saved.append(fig)

    monkeypatch.setattr(Figure, "savefig", savefig)
    yield saved
    plt.close("all")


@pytest.fixture(scope="module")
def pca(shadow):
    td = synthetic_grasps(shadow, 40)
    return PCA(shadow, 2).fit(td, seed=0), td


def _synergy_rows():
    return [{"model": m, "latent_dim": d, "seed": s, "reconstruction_mse_deg2": base / d + s}
            for s in (0, 1) for m, base in (("pca", 100.0), ("cvae_with_a_long_name", 50.0)) for d in (1, 2, 4)]


def _signals(n=60, grows=True):
    t = np.linspace(0, 3, n)
    phase = np.array(["approach"] * 20 + ["coin_1"] * 20 + ["lift"] * (n - 40))
    return {"time": t, "phase": phase, "state": (t > 2).astype(float), "mass": 0.05 + (0.01 * t if grows else 0 * t),
            "f_n": np.sin(t) + 1, "f_t": 0.2 * t, "f_n_filtered": np.sin(t) + 1, "f_t_filtered": 0.2 * t,
            "f_high": 0.5 * t + 1, "f_low": 0.4 * t + 0.05, "grasp_size": 0.05 - 0.002 * t, "slip_mm": t}


def _box() -> ObjectSpec:
    return ObjectSpec(name="box_medium", shape="box", size=[0.025, 0.02, 0.0375], mass=0.1)


def _poses(n: int, seed: int = 0):
    """Object poses in the hand frame ~40 cm from the mount, random orientations."""
    g = torch.Generator().manual_seed(seed)
    rotation = torch.nn.functional.normalize(torch.randn(n, 4, generator=g), dim=-1)
    position = torch.nn.functional.normalize(torch.randn(n, 3, generator=g), dim=-1) * 0.4
    return position, rotation


def test_each_figure_type_reads_alone(tmp_path, checked, pca, shadow):
    model, td = pca
    types = shadow.grasp_type_names
    latent_scatter(model, td, types, tmp_path / "scatter.png", seed=3)
    decoded_grid(model, td, lambda q: np.zeros((len(q), 8, 8, 3)), tmp_path / "grid.png", types, n=3, seed=3)
    reconstruction_plot(_synergy_rows(), tmp_path / "rec_lines.png")
    reconstruction_plot([r for r in _synergy_rows() if r["latent_dim"] == 2], tmp_path / "rec_bars.png")
    box_plot({"pca": np.array([50.0, 60.0]), "cvae_with_a_long_name@start": np.array([70.0, np.nan])}, tmp_path / "box.png")
    box_plot({"pca": np.array([np.nan])}, tmp_path / "box_empty.png")
    correlation_plot([{"variant": v, "smoothness_mean_n15": s, "reconstruction_mse_deg2": r, "success_mean": p}
                      for v, s, r, p in (("pca", 5.0, 80.0, 40.0), ("vae", 3.0, 40.0, 70.0))], tmp_path / "corr.png")
    plot_signals(_signals(), tmp_path / "signals.png", "rotate_place / chips_can (120 g) / feedback (G = 2) / seed 0")
    plot_signals(_signals(grows=False), tmp_path / "signals_flat.png", "pick_place / bottle / feedback (G = 1) / seed 1")
    mass_plot([{"experiment": MASS_GROWTH, "method": m, "final_mass_kg": 0.2, "drop_mass_kg": d, "gain": 0.5}
               for m, d in (("feedback", math.nan), ("no_release", 0.1), ("feedback", 0.15))], tmp_path / "mass.png")
    assert "G = 0.5" in checked[-1].axes[0].get_title()  # a G sweep's runs say which G they ran
    curve = [{"frames": 1000.0 * i, "return": float(i), "success_rate": 0.1 * (i > 3),
              "oriented_share": math.nan if i < 30 else 0.5} for i in range(40)]
    plot_curves({"vae d2 s0": curve, "pca s0": curve}, tmp_path / "curves.png", "TOG training: vae d2, seed 0",
                random={"mean_return": 1.0, "success_rate": 0.0, "oriented_share": math.nan})
    plot_seed_curves({"vae": [curve, curve[:30]], "pca": [curve]}, tmp_path / "seed_curves.png", "Figure 6.6: hammer")
    n = 12
    plot_target_distances({"target_distances": np.random.default_rng(0).random((n, 2)), "intent": np.arange(n) % 2,
                           "success": np.arange(n) % 3, "category": np.zeros(n, dtype=int)},
                          tmp_path / "distances.png", title="distances to targets: vae d2, seed 0")
    sampler_runs = {f"model{k}/vmf": {"success": {"average": 60.0 + k, "n": 90}, "per_cell": c,
                                      "heuristic": {"average": 55.0, "n": 90}} for k in (1, 2, 3) for c in (4,)}
    sampling_report._plot(sampler_runs, sampling_report._heuristic(sampler_runs), tmp_path / "sampler.png")
    sampling_report._size_plot({4: sampler_runs, 16: sampler_runs}, tmp_path / "size.png")
    position, rotation = _poses(6)
    pose_figure(_box(), ["tripod", "lateral"] * 3, position, rotation, tmp_path / "poses.png",
                held=torch.tensor([True, False] * 3))
    pose_figure(_box(), ["tripod"] * 6, position, rotation, tmp_path / "poses_one.png")
    object_pose_figure(td[:0], {"objects": ["box_medium"], "grasp_types": types}, {}, "cup", tmp_path / "none.png")
    assert len(checked) == 18
    assert all((tmp_path / p).stat().st_size for p in ("scatter.png", "poses.png", "curves.png", "none.png"))


def test_pose_panels_follow_the_manifest_and_zoom_to_the_object(tmp_path, checked):
    """Both chapter-5 pose figures order their panels by the manifest's grasp types (not by which type
    happens to come first), frame the object rather than the far hand mount, and say what a triad and its
    base marker mean."""
    types, n = ["tripod", "palmar_pinch", "lateral"], 9
    manifest = {"objects": ["box_medium"], "grasp_types": types}
    position, rotation = _poses(n)
    for order in (["lateral", "tripod", "palmar_pinch"], ["palmar_pinch", "lateral", "tripod"]):
        kinds = [order[i % 3] for i in range(n)]
        td = TensorDict({schema.GRASP_TYPE: schema.one_hot(kinds, types), schema.POSITION: position,
                         schema.ROTATION: rotation, schema.VERIFIED: torch.arange(n) % 2 == 0,
                         OBJECT_TYPE: torch.ones(n, 1)}, batch_size=[n])
        object_pose_figure(td, manifest, {"box_medium": _box()}, "box_medium", tmp_path / "poses.png")
        fig = checked[-1]
        panels = [ax for ax in fig.axes if ax.has_data()]
        assert [ax.get_title().split(" (")[0] for ax in panels] == ["tripod", "palmar pinch", "lateral"]
        radius_cm = 100 * float(np.linalg.norm(_box().size))
        assert all(radius_cm < ax.get_xlim()[1] < 2.5 * radius_cm for ax in panels)  # not the 40 cm mount distance
        legend = [t.get_text() for t in fig.legends[0].get_texts()]
        assert {"hand x axis", "hand y axis", "hand z axis", "held", "failed (did not hold)"} <= set(legend)


def test_undefined_oriented_share_is_a_gap(tmp_path, checked):
    """An iteration window without a success has no oriented share: the curve has a gap there, not 0."""
    curve = [{"frames": 1000.0 * i, "return": 1.0, "success_rate": float(i >= 20),
              "oriented_share": 1.0 if i >= 20 else math.nan} for i in range(40)]
    plot_curves({"run": curve}, tmp_path / "curves.png", "TOG training: run")
    oriented = checked[-1].axes[2].lines[0].get_ydata()
    assert np.isnan(oriented[:20]).all() and np.allclose(oriented[21:], 1.0)
