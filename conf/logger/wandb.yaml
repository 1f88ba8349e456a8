# Weights & Biases, offline: the run goes to <run dir>/wandb/offline-run-*; upload later with
# `wandb sync`. Online needs both logger.offline=false and logger.mode=online.
_target_: torchrl.record.loggers.WandbLogger
offline: true          # TorchRL then sets WANDB_MODE=dryrun process-wide (see tensorsyn/logging.py)
mode: offline          # passed to wandb.init, which then never contacts a server
project: tensorsyn
log_env_packages: true  # package versions into the run config, for reproducibility
