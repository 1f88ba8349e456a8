# Weights & Biases, offline: the run goes to <run dir>/wandb/offline-run-*; upload later with
# `wandb sync`. Online needs both logger.offline=false and logger.mode=online. One wandb run per
# Hydra job, named from its overrides, grouped by sweep, the composed config as its config.
_target_: tensorsyn.logging.WandbJobLogger
offline: true          # TorchRL then sets WANDB_MODE=dryrun process-wide
mode: offline          # passed to wandb.init, which then never contacts a server
project: tensorsyn
log_env_packages: true  # package versions into the run config, for reproducibility
