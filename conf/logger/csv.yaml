# Scalars as <run dir>/<exp_name>/scalars/<name>.csv (tensorsyn.logging.build_logger sets the dir).
_target_: torchrl.record.loggers.CSVLogger
video_format: pt
