# Worker processes, each with its own batch of environments (keep <= 2 on a shared 2-core machine).
backend: process
num_collectors: 2
options: null
