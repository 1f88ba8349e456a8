"""Tables and summary rates of the chapter-4 force experiments, from one row per episode."""

from __future__ import annotations

import math
from pathlib import Path


from tensorsyn.results_page import Departure, PagePart
from tensorsyn.runs import RUN_RECORD, NoResult, atomic_write_text, finished_runs, read_json, skipped_note
from tensorsyn.stats import clopper_pearson, judge, judge_seeds, mcnemar_exact, paired_bootstrap, t_interval

MASS_GROWTH = "mass_growth"   # the experiment whose rows the mass-growth table and plot count
COLUMNS = ("valid", "success", "dropped", "slip_mm", "peak_normal_n", "release_time_s", "post_release_speed",
           "false_release", "drop_mass_kg", "physics_error")


def _fmt(value) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    return "nan" if isinstance(value, float) and math.isnan(value) else f"{value:.3g}"


def results_table(rows: list[dict]) -> str:
    """Markdown table, one line per episode (experiment / prop / method / seed)."""
    head = "| experiment | prop | method | seed | " + " | ".join(COLUMNS) + " |"
    lines = [head, "|" + "---|" * (4 + len(COLUMNS))]
    for r in rows:
        vals = [_fmt(r[c]) for c in COLUMNS]
        lines.append(f"| {r['experiment']} | {r['prop']} | {r['method']} | {r['seed']} | " + " | ".join(vals) + " |")
    return "\n".join(lines) + "\n"


def no_grasp(row: dict) -> bool:
    """The episode had no latent point to run (its sample cannot open around the prop, or a search
    found none): a failure, counted (experiment.py ``NoAdmissibleLatent``)."""
    return bool(row.get("grasp_failure"))


def summary(rows: list[dict], methods: list[str]) -> dict[str, float]:
    """Episode counts, invalid (set-up), no-grasp (the sample could not grasp: failures) and
    physics-error counts, and per method the success and drop rates over its valid episodes."""
    out = {"episodes": len(rows), "invalid": sum(not r["valid"] for r in rows), "no_grasp": sum(map(no_grasp, rows)),
           "physics_errors": sum(bool(r["physics_error"]) for r in rows)}
    for method in methods:
        picked = [r for r in rows if r["method"] == method and r["valid"]]
        out[f"{method}/valid_episodes"] = len(picked)
        out[f"{method}/success_rate"] = sum(r["success"] for r in picked) / max(1, len(picked))
        out[f"{method}/drop_rate"] = sum(r["dropped"] for r in picked) / max(1, len(picked))
    return out


class NoValidEpisodes(NoResult):
    """Every episode of a force run was invalid (its set-up failed): there is no result to report."""


def require_valid_episodes(rows: list[dict]) -> None:
    """Raise :class:`NoValidEpisodes` naming the episode count and the invalid reasons counted by kind
    (the part of ``invalid_reason`` before its first colon) when no episode of ``rows`` is valid."""
    if any(r["valid"] for r in rows):
        return
    if not rows:
        raise NoValidEpisodes("no force episode ran (no experiment x prop x method x seed): there is no result to report")
    kinds: dict[str, int] = {}
    for r in rows:
        kind = str(r.get("invalid_reason") or "no reason recorded").split(":", 1)[0]
        kinds[kind] = kinds.get(kind, 0) + 1
    reasons = ", ".join(f"{n} x {kind}" for kind, n in sorted(kinds.items(), key=lambda kv: -kv[1]))
    first = next((r["invalid_reason"] for r in rows if r.get("invalid_reason")), None)
    raise NoValidEpisodes(f"all {len(rows)} force episodes are invalid ({reasons}; first: {first}): the set-ups failed, "
                          f"there is no result to report")


def _stat(values: list[float]) -> str:
    """mean and range over seeds, NaNs dropped."""
    v = [x for x in values if isinstance(x, (int, float)) and not math.isnan(x)]
    if not v:
        return "-"
    mean = sum(v) / len(v)
    return f"{mean:.3g}" if len(v) == 1 else f"{mean:.3g} [{min(v):.3g}, {max(v):.3g}]"


def method_table(rows: list[dict]) -> str:
    """Markdown: per experiment / prop / method, valid episodes of all, then over the valid ones
    successes, samples that could not grasp, drops, slip, peak normal force, release speed (mean
    [min, max] over seeds), false releases and physics errors (all episodes)."""
    head = ("| experiment | prop | method | valid | success | no grasp | dropped | slip (mm) | peak normal (N) | "
            "release speed (m/s) | false releases | physics errors |")
    lines = [head, "|" + "---|" * 12]
    keys = list(dict.fromkeys((r["experiment"], r["prop"], r["method"]) for r in rows))
    for e, p, m in keys:
        group = [r for r in rows if (r["experiment"], r["prop"], r["method"]) == (e, p, m)]
        valid = [r for r in group if r["valid"]]
        lines.append(f"| {e} | {p} | {m} | {len(valid)}/{len(group)} | {sum(int(r['success']) for r in valid)}/{len(valid)} | "
                     f"{sum(map(no_grasp, valid))} | {sum(int(r['dropped']) for r in valid)} | {_stat([r['slip_mm'] for r in valid])} | "
                     f"{_stat([r['peak_normal_n'] for r in valid])} | {_stat([r['post_release_speed'] for r in valid])} | "
                     f"{sum(int(r['false_release']) for r in valid)} | {sum(bool(r['physics_error']) for r in group)} |")
    return "\n".join(lines) + "\n"


def held_mass(row: dict) -> float:
    """kg the hand held: the mass at the drop, or the final mass if it never dropped (0 for a
    sample that could not grasp the cup)."""
    return row["final_mass_kg"] if math.isnan(row["drop_mass_kg"]) else row["drop_mass_kg"]


def mass_table(rows: list[dict]) -> str:
    """Markdown, mass growth: per method the mass held (at the drop, or all of it), drops,
    peak normal force and slip, mean [min, max] over seeds."""
    coins = [r for r in rows if r["experiment"] == MASS_GROWTH]
    lines = ["| method | seeds | mass held (kg) | dropped | peak normal (N) | slip (mm) | physics errors |", "|" + "---|" * 7]
    for m in dict.fromkeys(r["method"] for r in coins):
        group = [r for r in coins if r["method"] == m]
        lines.append(f"| {m} | {len(group)} | {_stat([held_mass(r) for r in group])} | {sum(int(r['dropped']) for r in group)} | "
                     f"{_stat([r['peak_normal_n'] for r in group])} | {_stat([r['slip_mm'] for r in group])} | "
                     f"{sum(bool(r['physics_error']) for r in group)} |")
    return "\n".join(lines) + "\n"


def mass_plot(rows: list[dict], path) -> "Path | None":
    """Mass held per method (one dot per seed, bar = mean), the mass-growth experiment; None without its rows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tensorsyn.plotting import save_figure

    coins = [r for r in rows if r["experiment"] == MASS_GROWTH]
    if not coins:
        return None
    methods = list(dict.fromkeys(r["method"] for r in coins))
    fig, ax = plt.subplots(figsize=(7, 4))
    for i, m in enumerate(methods):
        held = [1000 * held_mass(r) for r in coins if r["method"] == m]
        ax.bar(i, sum(held) / len(held), color="0.85", edgecolor="0.3", label="mean over seeds" if i == 0 else None)
        ax.scatter([i] * len(held), held, color="tab:red", zorder=3, s=18, label="one seed" if i == 0 else None)
    finals = [r["final_mass_kg"] for r in coins if not math.isnan(r["final_mass_kg"])]
    if finals:
        ax.axhline(1000 * max(finals), color="k", ls=":", lw=1, label="all coins in")
    ax.set_xticks(range(len(methods)), methods)
    ax.set(xlabel="force method", ylabel="mass held (g)")
    gains = sorted({r["gain"] for r in coins if "gain" in r})  # the controller's G (eq. 4.1), as run
    gain = f" (G = {', '.join(f'{g:g}' for g in gains)})" if gains else ""
    ax.set_title(f"Mass growth{gain}: mass held before the cup slipped", fontsize=10)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    fig.tight_layout()
    return save_figure(fig, path, dpi=90)


def write_report(rows: list[dict], out_dir) -> str:
    """``report.md`` (per-method tables, mass growth) and ``mass_growth.png`` in ``out_dir``; returns the text."""
    out_dir = Path(out_dir)
    text = "# Force experiments\n\n" + method_table(rows)
    if any(r["experiment"] == MASS_GROWTH for r in rows):
        text += "\n## Mass growth\n\n" + mass_table(rows)
        text += f"\n![mass growth]({mass_plot(rows, out_dir / 'mass_growth.png').name})\n"
    atomic_write_text(out_dir / "report.md", text)
    return text


# ---- the chapter-4 results page (launchers/report.py report=thesis) --------------------------------

FIVE = {"pick_place": ("bottle", "simple pick and place"),             # thesis 4.3.3: experiment -> (its prop, in words)
        "rotate_place": ("chips_can", "pick, rotate 90 deg and place"),
        "rotate_handover": ("chips_can", "pick, rotate 90 deg and hand over"),
        "pinch_handover": ("foam_brick", "pinch, rotate 180 deg and hand over"),
        "coins": ("plastic_cup", "cup handed over, coins added, handed back")}
FEEDBACK, OPEN_LOOP = "feedback", "open_loop"
THESIS_PROTOCOL = {"controller.release_test": "tangential", "controller.tangential": "sum", "runner.candidates": 1,
                   "controller.gain": 2.0, "runner.latent": "prior", "robot": None}   # what a run must match to be the default
EARLY, LATE = "[5,6,7,8,9]", "[10,11,12,13,14]"   # fresh episode seeds (0-4 made the experiments winnable), two runs
FEW, TEN = "[5,6,7]", "[5,6]"   # the variants' and the G sweep's seeds (feedback only), the ten props': the CPU budget
_RUN = ".venv/bin/python launchers/force.py runner.plots=false"
_FIVE = ("'only=[pick_place,rotate_place,rotate_handover,pinch_handover,coins,mass_growth]' 'experiments.pick_place.props=[bottle]' "
         "'~experiments.pick_place.prop_grasp_types'")
_MODEL = "synergy_run=CH4/default/five/synergy"   # the cVAE the first command trains, reused by the others
COMMANDS = (  # what fills the chapter-4 folder CH4 (``thesis_parts``' sweep_dir), about 40 CPU-minutes: the default
              # on seeds 5-14, the ten props on 5-6, the variants and the G sweep on 5-7 (feedback only)
    f"{_RUN} {_FIVE} 'runner.methods=[feedback,open_loop]' 'runner.seeds={EARLY}' hydra.run.dir=CH4/default/five",
    f"{_RUN} {_FIVE} 'runner.methods=[feedback,open_loop]' 'runner.seeds={LATE}' {_MODEL} hydra.run.dir=CH4/default/five_late",
    f"{_RUN} 'only=[pick_place]' 'experiments.pick_place.props=[paper_ball,plastic_cup,foam_brick,tennis_ball,apple,"
    f"chips_can,juice_box,soup_can,mustard_bottle]' 'runner.methods=[feedback,open_loop]' 'runner.seeds={TEN}' "
    f"{_MODEL} hydra.run.dir=CH4/default/ten_props",
    *(f"{_RUN} {_FIVE} 'runner.methods=[feedback]' 'runner.seeds={FEW}' {override} {_MODEL} hydra.run.dir=CH4/{name}"
      for name, override in (("release_net", "controller.release_test=net"), ("ft_mean", "controller.tangential=mean"),
                             ("admissible", "runner.candidates=256"))),
    *(f"{_RUN} 'only=[rotate_place,mass_growth]' 'runner.methods=[feedback]' 'runner.seeds={FEW}' "
      f"controller.gain={g} {_MODEL} hydra.run.dir=CH4/gain_{g}" for g in (0.5, 1.0, 3.0, 4.0)),
)


def _rate(rows: list[dict]) -> str:
    k, n = sum(int(r["success"]) for r in rows), len(rows)
    lo, hi = clopper_pearson(k, n)
    return f"{k}/{n} [{100 * lo:.0f}, {100 * hi:.0f}]%" if n else "-"


def _config_value(config: dict, dotted: str):
    node = config
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def configuration(config: dict) -> str:
    """``default`` for a run by the thesis' protocol (THESIS_PROTOCOL), else its departures, e.g.
    ``controller.gain=0.5`` (``a=x, b=y`` for several)."""
    diffs = []
    for key, want in THESIS_PROTOCOL.items():
        got = _config_value(config, key)
        if isinstance(want, float) and isinstance(got, (int, float)) and not isinstance(got, bool):
            same = math.isclose(float(got), want)
        else:
            same = got == want
        if not same:
            diffs.append(f"{key}={got}")
    return ", ".join(diffs) or "default"


def load_runs(sweep_dir) -> tuple[dict[str, list[dict]], dict[str, list[str]], list[str]]:
    """({configuration: episode rows}, {configuration: the commands that made them}, notes) from
    every finished force run below ``sweep_dir``; a later run's episode replaces an earlier one with
    the same (experiment, prop, method, seed), and the skipped runs (killed, failed) are named in the notes."""
    ok, skipped = finished_runs(sweep_dir, "results.json")
    rows: dict[str, dict[tuple, dict]] = {}
    commands: dict[str, list[str]] = {}
    notes = [note] if (note := skipped_note(skipped, sweep_dir)) else []
    for run_dir in ok:
        record = read_json(run_dir / RUN_RECORD) if (run_dir / RUN_RECORD).exists() else {}
        config = record.get("config", {})
        name = configuration(config)
        props = _config_value(config, "props.objects") or {}
        for r in read_json(run_dir / "results.json"):
            r = {**r, "mass_kg": (props.get(r["prop"]) or {}).get("mass", float("nan"))}
            rows.setdefault(name, {})[(r["experiment"], r["prop"], r["method"], int(r["seed"]))] = r
        overrides = " ".join(f"'{o}'" if any(c in o for c in "[]{}, ") else o for o in record.get("overrides", []))
        commands.setdefault(name, []).append(f".venv/bin/python launchers/force.py {overrides} "
                                             f"hydra.run.dir={Path(run_dir).as_posix()}".replace("  ", " "))
    return {k: list(v.values()) for k, v in rows.items()}, commands, notes


def _seeds(rows: list[dict]) -> list[int]:
    return sorted({int(r["seed"]) for r in rows})


def _paired(better: list[dict], worse: list[dict], value) -> tuple[list[float], list[float], int]:
    """Per seed, the mean of ``value(row)`` over the episodes both sets hold (same experiment, prop,
    seed; methods may differ), as two lists paired by seed, and the number of paired episodes."""
    key = lambda r: (r["experiment"], r["prop"], int(r["seed"]))
    b, w = {key(r): r for r in better}, {key(r): r for r in worse}
    common = sorted(set(b) & set(w))
    by_seed: dict[int, list[tuple[float, float]]] = {}
    for k in common:
        by_seed.setdefault(k[2], []).append((value(b[k]), value(w[k])))
    a = [sum(x for x, _ in v) / len(v) for v in by_seed.values()]
    c = [sum(y for _, y in v) / len(v) for v in by_seed.values()]
    return a, c, len(common)


def judge_paired_success(claim: str, better: list[dict], worse: list[dict]):
    """Claim "``better`` succeeds more often than ``worse``" on the same episodes: the mean over
    seeds of the per-seed success difference with a paired bootstrap interval over seeds (the
    exact McNemar discordant counts in the reason); unresolved without paired episodes."""
    a, b, n = _paired(better, worse, lambda r: float(r["success"]))
    if len(a) < 2:
        return judge(claim, float("nan"), float("nan"), float("nan"), len(a), "seeds", f"{n} paired episodes")
    mean, lo, hi = paired_bootstrap(a, b)
    key = lambda r: (r["experiment"], r["prop"], int(r["seed"]))
    wb = {key(r): r for r in worse}
    pairs = [(bool(r["success"]), bool(wb[key(r)]["success"])) for r in better if key(r) in wb]
    only_a, only_b, p = mcnemar_exact([x for x, _ in pairs], [y for _, y in pairs])
    return judge(claim, 100 * mean, 100 * lo, 100 * hi, len(a), "seeds (success difference, pp; paired bootstrap)",
                 f"{n} paired episodes, discordant {only_a} vs {only_b}, exact McNemar p = {p:.2g}")


def judge_rate(claim: str, rows: list[dict]):
    """Claim "succeeds in most episodes": the exact interval of the success rate minus 1/2 (pp)."""
    k, n = sum(int(r["success"]) for r in rows), len(rows)
    lo, hi = clopper_pearson(k, n)
    return judge(claim, 100 * (k / n - 0.5) if n else float("nan"), 100 * (lo - 0.5), 100 * (hi - 0.5), n,
                 "episodes (success rate - 50%, pp; Clopper-Pearson)", f"{k}/{n} succeeded")


def _valid(rows: list[dict], **match) -> list[dict]:
    return [r for r in rows if r["valid"] and all(r[k] == v for k, v in match.items())]


def _mean_t(values: list[float]) -> str:
    v = [x for x in values if not math.isnan(x)]
    if not v:
        return "-"
    mean, lo, hi = t_interval(v)
    return f"{mean:.3g}" if len(v) < 2 else f"{mean:.3g} [{lo:.3g}, {hi:.3g}]"


def _episode_table(rows: list[dict], keys: list[tuple[str, str]], label) -> str:
    """One line per (experiment, prop) x method: valid episodes, success with its exact interval,
    no-grasp samples, samples run although the admissibility test rejects them, drops, false releases, throws, peak normal force and slip (mean [t 95%])."""
    lines = ["| " + label[0] + " | method | seeds | success [95% CP] | no grasp | run, inadmissible | dropped | false releases | "
             "thrown | invalid | peak normal (N) | slip (mm) |", "|" + "---|" * 12]
    for exp, prop in keys:
        for method in dict.fromkeys(r["method"] for r in rows if (r["experiment"], r["prop"]) == (exp, prop)):
            group = [r for r in rows if (r["experiment"], r["prop"], r["method"]) == (exp, prop, method)]
            valid = [r for r in group if r["valid"]]
            grasped = [r for r in valid if not no_grasp(r)]
            seeds = _seeds(group)
            span = f"{seeds[0]}-{seeds[-1]}" if seeds == list(range(seeds[0], seeds[-1] + 1)) else ",".join(map(str, seeds))
            lines.append(f"| {label[1](exp, prop)} | {method} | {span} | {_rate(valid)} | {sum(map(no_grasp, valid))} | "
                         f"{sum(r.get('latent_admissible') is False for r in grasped)} | {sum(int(r['dropped']) for r in grasped)} | {sum(int(r['false_release']) for r in grasped)} | "
                         f"{sum(int(r['thrown']) for r in grasped)} | {len(group) - len(valid)} | "
                         f"{_mean_t([r['peak_normal_n'] for r in grasped])} | {_mean_t([r['slip_mm'] for r in grasped])} |")
    return "\n".join(lines)


def _five_rows(rows: list[dict]) -> list[dict]:
    return [r for r in rows if r["experiment"] in FIVE and r["prop"] == FIVE[r["experiment"]][0]]


def _five_part(rows: list[dict], commands: list[str]):
    five = _five_rows(rows)
    keys = [(e, p) for e, (p, _) in FIVE.items() if any(r["experiment"] == e for r in five)]
    part = PagePart("The five experiments (thesis 4.3.3, Figures 4.7-4.9)", commands=commands)
    part.tables.append(("Success per experiment, thesis protocol (feedback: the controller; open_loop: the dataset's "
                        "grasp size, no force feedback; the same episode seeds)",
                        _episode_table(five, keys, ("experiment (prop)", lambda e, p: f"{FIVE[e][1]} ({p})"))))
    for exp, prop in keys:
        fb = _valid(five, experiment=exp, method=FEEDBACK)
        part.verdicts.append(judge_rate(f"feedback performs the {FIVE[exp][1]} ({prop}), most episodes succeed", fb))
    fb, ol = _valid(five, method=FEEDBACK), _valid(five, method=OPEN_LOOP)
    if fb:
        part.verdicts.append(judge_rate(f"feedback performs the {len(keys)} experiments (pooled)", fb))
    if fb and ol:
        part.verdicts.append(judge_paired_success(
            f"feedback succeeds more often than the open loop over the {len(keys)} experiments (chapter 4 intro: open-loop "
            "position control may fail to grasp stably)", fb, ol))
    return part


def _ten_part(rows: list[dict], commands: list[str]):
    picks = [r for r in rows if r["experiment"] == "pick_place"]
    props = sorted(dict.fromkeys(r["prop"] for r in picks), key=lambda p: next(r["mass_kg"] for r in picks if r["prop"] == p))
    mass = {r["prop"]: r["mass_kg"] for r in picks}
    part = PagePart("Ten household props, pick and place (thesis 4.3.1: 1-380 g)", commands=commands)
    part.tables.append(("Pick and place per prop, lightest first",
                        _episode_table(picks, [("pick_place", p) for p in props],
                                       ("prop (mass)", lambda e, p: f"{p} ({1000 * mass[p]:.0f} g)"))))
    common = set.intersection(*({int(r["seed"]) for r in picks if r["prop"] == p} for p in props)) if props else set()
    fb = [r for r in _valid(picks, method=FEEDBACK) if int(r["seed"]) in common]
    ol = [r for r in _valid(picks, method=OPEN_LOOP) if int(r["seed"]) in common]
    on = f"seeds {','.join(map(str, sorted(common)))}, every prop"
    if fb:
        part.verdicts.append(judge_rate(f"feedback picks and places the {len(props)} props (pooled, {on})", fb))
    if fb and ol:
        part.verdicts.append(judge_paired_success(f"feedback succeeds more often than the open loop over the {len(props)} "
                                                  f"props ({on})", fb, ol))
    return part


def _mass_part(rows: list[dict], commands: list[str]):
    coins = [r for r in rows if r["experiment"] == MASS_GROWTH and r["valid"]]
    part = PagePart("Mass growth (the coins experiment's cup, 25 coins of 20 g: 8 g to 508 g)", commands=commands)
    lines = ["| method | seeds | mass held (kg), mean [t 95%] | held all | no grasp | peak normal (N) |", "|---|---|---|---|---|---|"]
    for m in dict.fromkeys(r["method"] for r in coins):
        group = [r for r in coins if r["method"] == m]
        full = sum(1 for r in group if math.isnan(r["drop_mass_kg"]) and not no_grasp(r))
        lo, hi = clopper_pearson(full, len(group))
        lines.append(f"| {m} | {len(group)} | {_mean_t([held_mass(r) for r in group])} | {full}/{len(group)} "
                     f"[{100 * lo:.0f}, {100 * hi:.0f}]% | {sum(map(no_grasp, group))} | "
                     f"{_mean_t([r['peak_normal_n'] for r in group if not no_grasp(r)])} |")
    part.tables.append(("Mass held before the cup first slipped 2 cm (all of it if never)", "\n".join(lines)))
    a, b, n = _paired(_valid(coins, method=FEEDBACK), _valid(coins, method=OPEN_LOOP), lambda r: 1000 * held_mass(r))
    if n:
        part.verdicts.append(judge_seeds("feedback holds more mass than the open loop as coins are added (4.3.3: the "
                                         "controller adapts to the growing weight)", a, b, unit="episode seeds (g held)"))
    return part


def _effect(variant: list[dict], default: list[dict]) -> str:
    """A variant's measured effect against the default on the same feedback episodes: success and
    mass held (variant - default), paired over seeds."""
    v, d = _valid(variant, method=FEEDBACK), _valid(default, method=FEEDBACK)
    episodes = [r for r in v if r["experiment"] != MASS_GROWTH]
    a, b, n = _paired(episodes, [r for r in d if r["experiment"] != MASS_GROWTH], lambda r: float(r["success"]))
    out = []
    if n:
        key = lambda r: (r["experiment"], r["prop"], int(r["seed"]))
        dk = {key(r) for r in d}
        both = [r for r in episodes if key(r) in dk]
        base = [r for r in d if key(r) in {key(x) for x in both}]
        text = f"feedback success {sum(int(r['success']) for r in both)}/{n} vs {sum(int(r['success']) for r in base)}/{n} (default)"
        if len(a) >= 2:
            mean, lo, hi = paired_bootstrap(a, b)
            text += f": {100 * mean:+.0f} pp [{100 * lo:+.0f}, {100 * hi:+.0f}] over {len(a)} seeds (paired bootstrap)"
        nv, nd = sum(map(no_grasp, both)), sum(map(no_grasp, base))
        text += f"; no-grasp samples {nv} vs {nd}; false releases {sum(int(r['false_release']) for r in both)} vs " \
                f"{sum(int(r['false_release']) for r in base)}"
        out.append(text)
    a, b, n = _paired([r for r in v if r["experiment"] == MASS_GROWTH], [r for r in d if r["experiment"] == MASS_GROWTH], held_mass)
    if n:
        mean, lo, hi = t_interval([x - y for x, y in zip(a, b)])
        out.append(f"mass held {sum(a) / len(a):.3f} vs {sum(b) / len(b):.3f} kg: {mean:+.3f} [{lo:+.3f}, {hi:+.3f}] kg "
                   f"over {len(a)} seeds (t)")
    return "; ".join(out) or "not measured"


def _departures(runs: dict[str, list[dict]]):
    default = runs.get("default", [])
    measured = lambda name: _effect(runs[name], default) if name in runs and default else "not measured"
    gains = sorted((float(k.split("=")[1]), k) for k in runs if k.startswith("controller.gain=") and "," not in k)
    return [
        Departure("4.2.2", "release when the angle between the net tangential fingertip force (world) and gravity exceeds 90 deg",
                  "the same, on every sample the experiment enables (not while closing, lifting or letting go); the variant: "
                  "the net fingertip force, normal components included, armed after 0.2 s of load along gravity, 30 mN floor",
                  "controller.release_test=net", measured("controller.release_test=net")),
        Departure("4.3.2 vs Fig. 4.7", "f_t: \"the sum of the x and y component forces\" (text); \"average tangential "
                  "force\" (Fig. 4.7 legend)", "sum (the text, twice, and where G = 2 was tuned)",
                  "controller.tangential=mean", measured("controller.tangential=mean")),
        Departure("4.2.3", "one latent point sampled from the cVAE prior per grasp",
                  "one seeded prior sample per episode, run even where the admissibility test rejects it; one whose pads "
                  "cannot open past the prop is a failed episode (counted, not excluded); the variant: "
                  "the first of 256 samples that can grasp the prop and squeezes it opposed within 10 deg",
                  "runner.candidates=256", measured("runner.candidates=256")),
        Departure("4.3.2", "G = 2.0 (tuned on the 380 g mustard bottle)", "G = 2.0",
                  "controller.gain=" + ",".join(f"{g:g}" for g, _ in gains) if gains else "controller.gain=0.5,1,3,4",
                  "; ".join(f"G = {g:g}: {measured(k)}" for g, k in gains) or "not measured"),
        Departure("4.3.2", "K = 100 per unit of the RH8D's grasp-size variable", "K = 0.0008 m/N per 50 Hz sample "
                  "(the same loop gain at this hand's grip stiffness; hand-specific, conf/force.yaml controller.K)",
                  effect="- (no variant)"),
        Departure("4.2.1", "eq. 4.2 as printed (never opens: both indicators vanish when f_n > f_high)",
                  "the signs the text and Figure 4.3 describe: close below f_low, open above f_high",
                  effect="- (the printed form cannot hold a grip)"),
    ]


def _gain_part(runs: dict[str, list[dict]]):
    default = runs.get("default", [])
    gains = sorted([(2.0, "default")] + [(float(k.split("=")[1]), k) for k in runs if k.startswith("controller.gain=") and "," not in k])
    if len(gains) < 2:
        return None
    swept = [r for g, k in gains if k != "default" for r in runs[k]]
    exps, seeds = {r["experiment"] for r in swept}, {int(r["seed"]) for r in swept}
    same = lambda rows: [r for r in rows if r["experiment"] in exps and int(r["seed"]) in seeds]  # the sweep's episodes
    lines = [f"| G | feedback success, {', '.join(sorted(exps - {MASS_GROWTH}))} [95% CP] | mass held (kg), mean [t 95%] | seeds |",
             "|---|---|---|---|"]
    for g, name in gains:
        fb = _valid(_five_rows(same(runs[name])), method=FEEDBACK)
        coins = _valid([r for r in same(runs[name]) if r["experiment"] == MASS_GROWTH], method=FEEDBACK)
        lines.append(f"| {g:g} | {_rate(fb)} | {_mean_t([held_mass(r) for r in coins])} | "
                     f"{','.join(map(str, _seeds(fb + coins)))} |")
    part = PagePart("The gain G of eq. 4.1, swept 0.5-4 (thesis 4.3.2: G = 2)")
    part.tables.append(("Feedback per G on the sweep's experiments and seeds (the G = 2 row: the default run's episodes)",
                        "\n".join(lines)))
    low = [(g, k) for g, k in gains if g < 2.0]
    if low and default:
        coins = lambda rows: _valid([r for r in rows if r["experiment"] == MASS_GROWTH], method=FEEDBACK)
        a, b, n = _paired(coins(default), coins(runs[low[0][1]]), lambda r: 1000 * held_mass(r))
        if n:
            part.verdicts.append(judge_seeds(f"G = 2 holds more of the growing mass than G = {low[0][0]:g} "
                                             "(4.2.1: G carries the friction coefficient and a safety margin)", a, b,
                                             unit="episode seeds (g held)"))
    return part


def thesis_parts(sweep_dir) -> list:
    """The chapter-4 page parts from the force runs below ``sweep_dir`` (any layout; a run's
    configuration is read from its ``run.json``: the thesis' protocol, or which departure): the five
    experiments, the ten-prop table and the mass growth by the default with exact intervals and
    paired feedback-vs-open-loop verdicts, the G sweep, and the departures table with each variant's
    measured effect on the same seeds. No runs: one part naming the commands that make them."""
    commands = [c.replace("CH4", Path(sweep_dir).as_posix()) for c in COMMANDS]
    runs, made, notes = load_runs(sweep_dir) if Path(sweep_dir).is_dir() else ({}, {}, [])
    departures = _departures(runs)
    if "default" not in runs:
        return [PagePart("Chapter 4 experiments", departures=departures, commands=commands,
                         notes=[f"No force run by the thesis' protocol under `{sweep_dir}`: the commands above fill it "
                                "(about 40 CPU-minutes).", *notes])]
    default, used = runs["default"], made["default"]
    parts = [_five_part(default, used), _ten_part(default, used), _mass_part(default, used)]
    parts[0].departures = departures
    gain = _gain_part(runs)
    if gain is not None:
        parts.append(gain)
    others = PagePart("Runs of the variants", commands=[c for k, cs in made.items() if k != "default" for c in cs],
                      notes=[f"Configurations found: {', '.join(sorted(runs))}.", *notes])
    return parts + [others]
