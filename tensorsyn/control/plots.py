"""Controller signal plots like thesis Figures 4.7 / 4.9: normal force with its two thresholds,
tangential force and grasp size over time, the background coloured by trajectory phase, and the
object mass when it grows (coins). Legends sit outside the axes, clear of the curves."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tensorsyn.plotting import save_figure


def plot_signals(signals: dict[str, np.ndarray], path: str | Path, title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = signals["time"]
    phase = np.array([p.split("_")[0] if p.startswith("coin_") else p for p in signals["phase"].tolist()])  # one band colour for all coins
    grows = np.ptp(signals["mass"]) > 1e-9 if len(signals["mass"]) else False
    fig, axes = plt.subplots(3 if grows else 2, 1, figsize=(11, 7.5 if grows else 5.5), sharex=True)
    ax_f, ax_g = axes[0], axes[1]
    names = list(dict.fromkeys(phase.tolist()))
    colours = plt.cm.Pastel1(np.linspace(0, 1, max(len(names), 2)))
    for name, colour in zip(names, colours):
        idx = np.flatnonzero(phase == name)
        for ax in (ax_f, ax_g):
            ax.axvspan(t[idx[0]], t[idx[-1]], color=colour, alpha=0.6, lw=0, label=name if ax is ax_f else None)
    release = np.flatnonzero(signals["state"] > 0)
    if len(release):
        for ax in (ax_f, ax_g):
            ax.axvline(t[release[0]], color="k", ls=":", lw=1, label="RELEASE switch" if ax is ax_g else None)
    if not np.all(np.isnan(signals["f_n_filtered"])):
        ax_f.plot(t, signals["f_n_filtered"], color="tab:blue", label="normal (filtered)")
        ax_f.plot(t, signals["f_high"], color="tab:purple", ls="--", label="high threshold")
        ax_f.plot(t, signals["f_low"], color="goldenrod", ls="--", label="low threshold")
        ax_f.plot(t, signals["f_t_filtered"], color="tab:green", label="tangential (filtered)")
    else:  # open loop: no controller, show the true forces
        ax_f.plot(t, signals["f_n"], color="tab:blue", label="normal (true)")
        ax_f.plot(t, signals["f_t"], color="tab:green", label="tangential (true)")
    finite = np.concatenate([signals["f_n"], signals["f_high"]])
    finite = finite[np.isfinite(finite)]
    ax_f.set_ylim(-0.1, max(0.5, min(np.percentile(finite, 99) * 1.2, 20.0)) if len(finite) else 1.0)
    ax_f.set_ylabel("force (N)")
    ax_f.legend(loc="upper left", bbox_to_anchor=(1.08, 1.0), fontsize=7, borderaxespad=0.0)
    fig.suptitle(title)
    ax_g.plot(t, 100 * signals["grasp_size"], color="tab:red", label="grasp size")
    ax_g.set_ylabel("grasp size (cm)")
    ax_g.set_xlabel("time (s)")
    ax2 = ax_g.twinx()
    ax2.plot(t, signals["slip_mm"], color="0.3", lw=0.8, label="slip")
    ax2.set_ylabel("slip (mm)")
    lines = [ln for ln in ax_g.get_lines() + ax2.get_lines() if not ln.get_label().startswith("_")]
    ax_g.legend(lines, [ln.get_label() for ln in lines], loc="upper left", bbox_to_anchor=(1.08, 1.0), fontsize=7,
                borderaxespad=0.0)
    if grows:
        axes[2].plot(t, 1000 * signals["mass"], color="tab:brown")
        axes[2].set_ylabel("object mass (g)")
        axes[2].set_xlabel("time (s)")
        ax_g.set_xlabel("")
    fig.tight_layout()
    return save_figure(fig, path, dpi=90)
