# TensorBoard event files in <run dir>/<exp_name>/ (tensorsyn.logging.build_logger sets the dir).
_target_: torchrl.record.loggers.TensorboardLogger
