# Chapter 6 by the thesis' protocol (launchers/tog.py defaults: Shadow hand on a floating 6-DoF palm, three
# tools drawn per episode, best checkpoint by the periodic evaluation, equal frames per run: no time cap).
# Resumable: a finished run is skipped, so the same command continues a cut-short benchmark.
#   python launchers/benchmark.py benchmark=chapter6 out_dir=outputs/thesis/chapter6
#   python launchers/report.py report=thesis sweep_dir=outputs/thesis 'report.chapters=[chapter6]'
# Seeds are the outer axis: a benchmark cut short has whole seeds of every table. A smoke run of the
# machinery (every run a few iterations):
#   python launchers/benchmark.py benchmark=chapter6 out_dir=/tmp/ch6 'benchmark.axes.seed=[0]' \
#     benchmark.extra='train.iterations=2 train.n_envs=2 train.eval_every=1 eval.episodes=6 eval.periodic_episodes=2 eval.n_envs=2 collector=direct'
_target_: tensorsyn.benchmark.Benchmark
name: chapter6
extra: ""                  # overrides added to every call (a smoke run's sizes)
axes:
  seed: [0, 1, 2, 3, 4]    # training seeds; the page's intervals and paired differences are over these
  action: [joint, pca, vae]
  latent_dim: [1, 2, 3, 4, 5]
steps:
  # Table 6.1 (and Figures 6.6, 6.7): 1600 x 32 envs x 40 steps = 2.05M frames per run. The tools are drawn
  # per episode, so eval.episodes=3000 gives about 1000 evaluation episodes per tool (the page shows the counts).
  table61:
    launcher: tog
    over: [seed, action]
    only: {action: [joint, pca]}
    args: >-
      action={action} seed={seed} train.iterations=1600 train.max_minutes=null eval.episodes=3000 progress=false
  # The proposed policy (VAE, latent dim 2, category observed) also on the nine unseen variants (Table 6.4),
  # 3000 episodes each (the thesis: 2000)
  table61_vae:
    launcher: tog
    over: [seed, action]
    only: {action: [vae]}
    args: >-
      action={action} seed={seed} train.iterations=1600 train.max_minutes=null eval.episodes=3000 eval.variants=true
      progress=false
  # Table 6.2 (and Figure 6.8): the VAE's latent dim 1-5, two seeds, 800 x 32 x 40 = 1.02M frames
  table62:
    launcher: tog
    over: [seed, latent_dim]
    only: {seed: [0, 1]}
    args: >-
      action=vae action.model.latent_dim={latent_dim} seed={seed} train.iterations=800 train.max_minutes=null
      eval.episodes=3000 progress=false
  # Table 6.3 (and Figure 6.9): without the category observation; "with" is Table 6.2's latent dim 2 (same
  # frames, same seeds)
  table63:
    launcher: tog
    over: [seed]
    only: {seed: [0, 1]}
    args: >-
      action=vae task.task.observe_category=false seed={seed} train.iterations=800 train.max_minutes=null
      eval.episodes=3000 progress=false
