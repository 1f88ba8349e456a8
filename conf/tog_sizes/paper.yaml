# @package _global_
# TOG at scale=paper, over conf/tog.yaml's own nodes (train, policy, task, ppo, eval): the thesis 6.2
# sizes, 2048 parallel environments, 20,000 epochs, GRU 768 + MLP 768-512-256, the three tools, 5000
# evaluation trials. Pair with collector=ray or collector=submitit.
train:
  n_envs: 2048
  iterations: 20000
  max_minutes: null
  eval_every: 1000
  checkpoint_every: 500
policy:
  recurrent:
    hidden_size: 768
  mlp: [768, 512, 256]
  critic_mlp: [768, 512, 256]
task:
  task:
    tools: [hammer, flashlight, bulb]
ppo:
  minibatches: 8
eval:
  episodes: 5000
  n_envs: 100
  variants: true
