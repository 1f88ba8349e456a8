"""Runs that cannot mean anything fail clearly: a synergy fit on too few grasps or asked about a
condition it has no grasp of, an experiment whose dataset lacks what it needs (before any physics),
a force or regrasp run whose every episode is invalid (run.json ``failed``), a hand without digit roles."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from hydra.utils import instantiate
from omegaconf import OmegaConf

from tensorsyn.control import ForceExperimentRunner
from tensorsyn.control.experiment import MissingPrerequisite
from tensorsyn.control.results import NoValidEpisodes, require_valid_episodes
from tensorsyn.data import DatasetError, bundled_dataset_path, load_dataset, schema
from tensorsyn.hands import HandSpec
from tensorsyn.regrasp import NoValidExecutions, require_executions, select_grasps
from tensorsyn.runs import RUN_RECORD, start_run
from tensorsyn.synergy import CVAE, UnsupportedFit, load
from tensorsyn.synergy.synthetic import synthetic_grasps
from tests.conftest import CONF, load_conf

ROOT = Path(__file__).resolve().parents[1]
MODELS = ["pca", "ae", "vae", "cvae", "bcgplvm_linear", "bcgplvm_mlp", "bcgplvm_rbf"]
pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def grasps(shadow):
    return synthetic_grasps(shadow, 200, noise=0.01)


@pytest.fixture(scope="module")
def bundled(shadow):
    return load_dataset(bundled_dataset_path(shadow.name), shadow)


# ---- synergy fits ------------------------------------------------------------------------------
@pytest.mark.parametrize("name", MODELS)
def test_a_fit_on_one_grasp_fails_naming_count_need_and_model(name, shadow, grasps):
    model = instantiate(OmegaConf.load(CONF / "model" / f"{name}.yaml"), hand=shadow)
    with pytest.raises(UnsupportedFit, match=rf"{model.name} \(latent_dim=2.*\) cannot be fit on 1 grasp: "
                                             r"it needs at least 4 \(latent_dim \+ 2\)"):
        model.fit(grasps[:1], seed=0, progress=False)
    assert not model.fitted
    model.fit(grasps[:4], seed=0, progress=False)  # latent_dim + 2 grasps: allowed


def test_a_subset_dataset_fits_and_an_asked_condition_without_grasps_is_refused(shadow, grasps, tmp_path):
    """A dataset of one grasp type (dataset.grasp_types=[tripod]) is legitimate; asking the model
    about a type it has no grasp of is not, at fit or on the loaded model."""
    types = shadow.grasp_type_names
    tripod = grasps[grasps[schema.GRASP_TYPE][:, types.index("tripod")] > 0]
    model = CVAE(shadow, 2, condition_keys=[schema.GRASP_TYPE], epochs=1)
    model.fit(tripod, seed=0, progress=False, asked={schema.GRASP_TYPE: (types, ["tripod"])})
    model.save(tmp_path)
    with pytest.raises(UnsupportedFit, match=r"cvae \(latent_dim=2, conditioned on \['grasp_type'\]\) is asked about "
                                             rf"grasp_type=\['lateral'\], with 0 of its {len(tripod)} training grasps.*"
                                             r"the training grasps have grasp_type \['tripod'\]"):
        load(tmp_path).check_support({schema.GRASP_TYPE: (types, ["tripod", "lateral"])})
    refused = CVAE(shadow, 2, condition_keys=[schema.GRASP_TYPE], epochs=1)
    with pytest.raises(UnsupportedFit, match=r"grasp_type=\['lateral'\]"):
        refused.fit(tripod, seed=0, progress=False, asked={schema.GRASP_TYPE: (types, ["lateral"])})
    assert not refused.fitted
    # a key the model is not conditioned on is not asked about
    CVAE(shadow, 2, condition_keys=[schema.OBJECT_SHAPE], epochs=1).fit(
        tripod, seed=0, progress=False, asked={schema.GRASP_TYPE: (types, ["lateral"])})


def test_the_synergy_launcher_refuses_one_grasp_in_one_line(shadow, grasps, tmp_path):
    from tensorsyn.data import save_dataset

    data = save_dataset(grasps[:1], tmp_path / "one", {"hand": shadow.name, "joints": shadow.joints,
                                                      "grasp_types": shadow.grasp_type_names})
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, str(ROOT / "launchers" / "synergy.py"), "model=pca", f"data.path={data}",
                          "figures=false", f"hydra.run.dir={out}"], cwd=ROOT, capture_output=True, text=True,
                         timeout=120, env={"MUJOCO_GL": "osmesa", "PATH": "/usr/bin:/bin", "PYTHONPATH": str(ROOT)})
    assert res.returncode == 1
    assert "error: pca (latent_dim=2) cannot be fit on 1 grasp: it needs at least 4" in res.stderr
    record = json.loads((out / RUN_RECORD).read_text())
    assert record["status"] == "failed" and "cannot be fit on 1 grasp" in record["error"]


# ---- what the experiments need, before any physics ------------------------------------------------
def _experiment(name: str, props: list[str], grasp_type: str, **per_prop):
    exp = SimpleNamespace(name=name, props=props, grasp_type=grasp_type)
    exp.for_prop = lambda prop: SimpleNamespace(name=name, props=props, grasp_type=per_prop.get(prop, grasp_type))
    return exp


def test_force_prerequisites_name_every_missing_grasp_type_and_prop(shadow, bundled):
    """The bundled Shadow dataset has no parallel extension grasp: the force experiments say so (and
    name an unknown prop) before a task is built."""
    td, manifest = bundled
    props = load_conf("objects", "household")
    plan = ForceExperimentRunner.prerequisites({"pick_place": _experiment("pick_place", ["bottle", "apple"], "tripod",
                                                                          apple="lateral_tripod")}, props, td, manifest)
    assert [(e.grasp_type, p) for e, p, _ in plan] == [("tripod", "bottle"), ("lateral_tripod", "apple")]
    assert all(td[r.index][schema.VERIFIED] for _, _, r in plan)
    experiments = {"a": _experiment("a", ["bottle", "teapot"], "tripod"), "b": _experiment("b", ["bottle"], "parallel_extension")}
    with pytest.raises(MissingPrerequisite) as err:
        ForceExperimentRunner.prerequisites(experiments, props, td, manifest)
    message = str(err.value)
    assert "2 of 3 (experiment, prop)" in message and "a: prop 'teapot': unknown object 'teapot'; known: ['paper_ball'" in message
    assert "b: the dataset has no verified 'parallel_extension' grasp of a cylinder" in message
    assert isinstance(err.value, DatasetError)  # the launcher prints it as one line


def test_force_prerequisites_refuse_a_model_without_the_experiments_grasp_type(shadow, bundled):
    td, manifest = bundled
    types = manifest["grasp_types"]
    lateral = td[td[schema.GRASP_TYPE][:, types.index("lateral")] > 0]
    model = CVAE(shadow, 2, condition_keys=[schema.GRASP_TYPE, schema.GRASP_SIZE], epochs=1).fit(lateral, seed=0,
                                                                                                  progress=False)
    props = load_conf("objects", "household")
    with pytest.raises(UnsupportedFit, match=r"asked about grasp_type=\['tripod'\]"):
        ForceExperimentRunner.prerequisites({"p": _experiment("p", ["bottle"], "tripod")}, props, td, manifest,
                                            model=model)


def test_regrasp_grasp_set_names_the_grasp_types_the_dataset_lacks(bundled):
    """``grasp_types`` filters (the default set lists types the Shadow dataset lacks on the box); too
    few grasps left is an error naming the counts per type there and the listed types with none."""
    td, manifest = bundled
    assert len(select_grasps(td, manifest, "box_large", "x", 4, ["palmar_pinch", "parallel_extension"])) == 4
    with pytest.raises(DatasetError, match=r"grasp_set.n_grasps=16: the dataset has only 7 verified grasps of types "
                                           r"\['palmar_pinch', 'parallel_extension'\] of 'box_large' side 'x' \(it has "
                                           r"there, per type: \{'palmar_pinch': 7, .*\}; none of \['parallel_extension'\]\)"):
        select_grasps(td, manifest, "box_large", "x", 16, ["palmar_pinch", "parallel_extension"])


def test_the_regrasp_launcher_refuses_a_lacking_grasp_type_before_training(tmp_path):
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, str(ROOT / "launchers" / "regrasp.py"), "grasp_set.grasp_types=[parallel_extension]",
                          f"hydra.run.dir={out}"], cwd=ROOT, capture_output=True, text=True, timeout=120,
                         env={"MUJOCO_GL": "osmesa", "PATH": "/usr/bin:/bin", "PYTHONPATH": str(ROOT)})
    assert res.returncode == 1
    assert ("error: grasp_set.n_grasps=16: the dataset has only 0 verified grasps of types ['parallel_extension'] of "
            "'box_large' side 'x'") in res.stderr and "none of ['parallel_extension'])" in res.stderr
    assert json.loads((out / RUN_RECORD).read_text())["status"] == "failed"
    assert not list(out.glob("regrasp_*"))  # no model trained, nothing simulated


# ---- runs whose every episode is invalid ---------------------------------------------------------
def _invalid(reason: str) -> dict:
    return {"valid": False, "invalid_reason": reason, "method": "feedback", "success": 0.0}


def test_an_all_invalid_force_run_ends_failed_with_its_metrics_and_the_reasons(tmp_path):
    rows = [_invalid("pre-contact movement: the prop moved 7.0 mm before the first hand contact"),
            _invalid("pre-contact movement: the prop moved 9.1 mm before the first hand contact"),
            _invalid("unreachable pose: jaco: no start pose for the palm")]
    require_valid_episodes(rows + [{"valid": True}])  # one valid episode: a result
    with pytest.raises(NoValidEpisodes, match="no force episode ran"):
        require_valid_episodes([])
    cfg = OmegaConf.create({"seed": 0})
    with pytest.raises(NoValidEpisodes):
        with start_run(cfg, name="force", run_dir=tmp_path) as run:
            run.finish({"episodes": 3, "invalid": 3}, None)
            require_valid_episodes(rows)
    record = json.loads((tmp_path / RUN_RECORD).read_text())
    assert record["status"] == "failed" and record["metrics"] == {"episodes": 3, "invalid": 3}
    assert ("all 3 force episodes are invalid (2 x pre-contact movement, 1 x unreachable pose; first: "
            "pre-contact movement: the prop moved 7.0 mm") in record["error"]


def test_an_all_excluded_regrasp_run_names_why_the_settles_failed():
    results = {"excluded": np.array([True] * 6), "settle_held": np.array([False] * 3),
               "settle_contacts_ok": np.array([False, True, True]), "settle_drift": np.array([0.1, 0.04, 0.01]),
               "settle_rotation": np.array([0.1, 0.2, 1.0])}
    with pytest.raises(NoValidExecutions, match=r"all 6 regrasp executions are excluded: .*\(3 of 3 settles \(start "
                                                r"grasp x run\) failed: 1 x not pinched, 2 x pinched but moved past "
                                                r"regrasp.protocol.max_drift / max_rotation, largest drift 40.0 mm, "
                                                r"rotation 57.3 deg\)"):
        require_executions(results)
    require_executions({**results, "excluded": np.array([True] * 5 + [False])})


# ---- digit roles ---------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(p.stem for p in (CONF / "hand").glob("*.yaml")))
def test_shipped_roles_are_the_implicit_order_they_replace(name):
    """Today's behaviour: thumb, index, middle were the first three fingertips, and the thumb the
    digit of the first fingertip (and of grasp_size_tips[0])."""
    hand = load_conf("hand", name)
    assert hand.role_tips("thumb", "index", "middle") == list(hand.fingertips)[:3]
    assert hand.role_digit("thumb") == next(iter(hand.fingertips)) == hand.grasp_size_tips[0]


def _shadow_cfg(**changes) -> dict:
    cfg = OmegaConf.to_container(OmegaConf.load(CONF / "hand" / "shadow.yaml"))
    cfg.pop("_target_")
    return {**cfg, **changes}


@pytest.mark.parametrize("roles, message", [
    ({"thumb": "xx"}, r"roles.thumb names unknown fingertip 'xx' \(fingertips: \['th', 'ff'"),
    ({"pinky": "lf"}, r"roles.pinky is not a digit role; the roles are \['thumb', 'index', 'middle'\]"),
    ({"thumb": "th", "index": "th"}, "gives one fingertip more than one role"),
])
def test_roles_are_checked_against_the_fingertips(roles, message):
    with pytest.raises(ValueError, match=message):
        HandSpec(**_shadow_cfg(roles=roles))


def test_a_hand_without_a_role_a_task_needs_says_which():
    hand = HandSpec(**_shadow_cfg(roles={"thumb": "th"}))
    with pytest.raises(ValueError, match=r"conf/hand/shadow.yaml `roles` must map \['thumb', 'index', 'middle'\] to "
                                         r"fingertips .*it lacks \['index', 'middle'\]"):
        hand.role_tips("thumb", "index", "middle")
    reordered = HandSpec(**_shadow_cfg(fingertips={k: v for k, v in reversed(_shadow_cfg()["fingertips"].items())}))
    assert reordered.role_tips("thumb", "index") == ["th", "ff"] and reordered.role_digit("thumb") == "th"
