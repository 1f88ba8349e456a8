"""The README's code runs as written: "Compose modules in code" (load, decode, chain with the
controller, step), and the modules' errors name what is missing or wrong; every launcher command of
the README and docs/usage composes."""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictSequential

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
GUIDES = [ROOT / "README.md", *sorted((ROOT / "docs" / "usage").glob("*.md"))]


def _section(title: str) -> str:
    start = README.index(f"## {title}\n")
    end = README.find("\n## ", start + 1)
    return README[start:end if end > 0 else None]


@pytest.fixture(scope="module")
def compose_run(tmp_path_factory):
    """The section's training command, shortened (fewer epochs) and into a temporary run dir."""
    section = _section("Compose modules in code")
    command = re.search(r"```bash\n(.*?)\n```", section, re.S).group(1)
    run_dir = tmp_path_factory.mktemp("compose") / "run"
    args = command.split()[1:]  # drop the interpreter
    args = [a.strip("'") for a in args if not a.startswith("hydra.run.dir=")]
    out = subprocess.run([sys.executable, *args, f"hydra.run.dir={run_dir}", "model.epochs=30", "figures=false",
                          "progress=false"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    return section, run_dir


def test_compose_section_runs_as_written(compose_run, monkeypatch):
    section, run_dir = compose_run
    code = re.search(r"```python\n(.*?)\n```", section, re.S).group(1)
    assert 'load("outputs/compose_demo")' in code
    monkeypatch.chdir(ROOT)
    scope: dict = {}
    exec(compile(code.replace("outputs/compose_demo", str(run_dir)), "README.md", "exec"), scope)
    td = scope["td"]
    assert scope["postures"].shape == (4, scope["hand"].n_joints) and torch.isfinite(scope["postures"]).all()
    assert td.batch_size == (4,) and torch.isfinite(td["posture"]).all()
    assert (td["grasp_size"] < 0.08).all()  # 20 mN is below f_low (50 mN, no tangential load): the grasp closed


def test_modules_name_what_is_missing_or_wrong(compose_run, shadow):
    from tensorsyn.data import schema
    from tensorsyn.synergy import load
    from tensorsyn.synergy.keys import SYNERGY_Z

    model = load(compose_run[1])
    one_hot = schema.one_hot(["tripod"] * 2, shadow.grasp_type_names)
    size = torch.tensor([0.03, 0.05])
    flat = TensorDict({"synergy_z": torch.zeros(2, 2), "grasp_type": one_hot, "grasp_size": size}, [2])
    with pytest.raises(KeyError, match=r"cvae.decoder needs \[\('synergy', 'z'\)\].*nested key"):
        TensorDictSequential(model.conditioner, model.decoder)(flat)
    no_condition = TensorDict({SYNERGY_Z: torch.zeros(2, 2)}, [2])
    with pytest.raises(KeyError, match="needs \\['condition'\\].*chain model.conditioner first"):
        model.decoder(no_condition)
    index = TensorDict({SYNERGY_Z: torch.zeros(2, 2), "grasp_type": torch.tensor([0.0, 3.0]), "grasp_size": size}, [2])
    with pytest.raises(ValueError, match=r"'grasp_type' has width 1 per row, but the model was trained on a one-hot "
                                         r"of width \d+ per row; an index must be one-hot encoded"):
        model.conditioner(index)
    with pytest.raises(ValueError, match=r"the condition has width 3, but the model was trained on width \d+ = "
                                         r"grasp_type \(\d+\) \+ grasp_size \(1\)"):
        model.decode(torch.zeros(2, 2), torch.zeros(2, 3))


def test_train_on_your_own_grasps_walkthrough_runs_as_written(tmp_path):
    """Every command of the walk-through, as written, with its outputs moved to a temporary folder."""
    block = re.search(r"```bash\n(.*?)\n```", _section("Train on your own grasps"), re.S).group(1)
    commands = [line for line in block.splitlines() if line.startswith(".venv/bin/python")]
    assert len(commands) == 3
    for command in commands:
        args = command.replace("outputs/my_grasps", str(tmp_path)).split()[1:]
        out = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=600)
        assert out.returncode == 0, (command, out.stderr[-3000:])
    assert (tmp_path / "grasps.csv").exists()
    for model in ("pca", "cvae"):
        assert (tmp_path / "sweep" / f"{model}_d2" / "metrics.json").exists()
    assert "| cvae |" in (tmp_path / "sweep" / "smoothness_table.md").read_text()
    assert (tmp_path / "sweep" / "reconstruction_error.png").exists()


def _launcher_commands() -> list[tuple[str, str, list[str]]]:
    """(file, launcher, arguments) of every `launchers/<name>.py` line in the guides' bash blocks."""
    commands = []
    for path in GUIDES:
        for block in re.findall(r"```bash\n(.*?)\n```", path.read_text(), re.S):
            for line in block.replace("\\\n", " ").splitlines():
                match = re.match(r"\s*(?:\.venv/bin/)?python launchers/(\w+)\.py(.*)", line)
                if match:
                    args = re.sub(r"<[^>]*>", "x", match.group(2).split(" #")[0])  # a placeholder: any value
                    commands.append((path.name, match.group(1), shlex.split(args)))
    return commands


def test_every_documented_command_composes():
    """A misspelled override or option in a guide fails here (first value of each sweep; hydra.* left to Hydra)."""
    from hydra import compose, initialize_config_dir
    from hydra.core.override_parser.overrides_parser import OverridesParser

    commands = _launcher_commands()
    assert len(commands) > 40 and {launcher for _, launcher, _ in commands} >= {
        "datagen", "synergy", "regrasp", "force", "graspgen", "sampler", "tog", "report", "benchmark"}
    parser = OverridesParser.create()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        for name, launcher, args in commands:
            overrides = []
            for override in parser.parse_overrides([a for a in args if a not in ("-m", "--multirun")]):
                if override.key_or_group.startswith("hydra"):
                    continue
                key = override.input_line.split("=", 1)[0]
                value = next(iter(override.sweep_string_iterator())) if override.is_sweep_override() else None
                overrides.append(override.input_line if value is None else f"{key}={value}")
            try:
                compose(config_name=launcher, overrides=overrides)
            except Exception as error:  # noqa: BLE001 - reported with the command that raised it
                raise AssertionError(f"{name}: launchers/{launcher}.py {' '.join(args)}: {error}") from error
