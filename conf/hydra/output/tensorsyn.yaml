# @package hydra
# Where every launcher's runs go (primary configs: `- override hydra/output: tensorsyn`); a launcher
# that names its runs after a choice (synergy: the model) overrides only run.dir / sweep.subdir.
# (version_base 1.3: Hydra does not chdir into the run dir.) sweep.dir is resolved before any job
# exists, where the ${hydra:...} resolver fails ("HydraConfig was not set"): it reads the node instead.
run:
  dir: outputs/${hydra:job.name}/${now:%Y-%m-%d_%H-%M-%S}
sweep:
  dir: outputs/multirun/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
  subdir: ${hydra:job.num}
