# Small defaults: learn on 2 CPU cores in about 30 minutes.
