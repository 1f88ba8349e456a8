# Every core in one run (tensorsyn/rl/collectors.py process_collector): one worker process per core,
# each stepping its own batch of train.n_envs environments; each PPO iteration trains on one worker's
# batch as it arrives while the other workers keep collecting (TorchRL's MultiAsyncCollector; a
# batch may come from the policy one or two updates old).
_target_: tensorsyn.rl.collectors.process_collector
_partial_: true
num_collectors: null            # null: one per core this process may use
