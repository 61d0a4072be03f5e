task: standing
num_envs: 512
steps_per_env: 24
hidden:
- 256
- 256
- 256
learning_rate: 0.001
init_std: 0.25
iterations: 100000
budget_minutes: 16.0
save_every: 10
curriculum_iterations: 1500
command_scale_start: 0.1
command_scale_step: 0.02
seed: 0
num_threads: 2
checkpoint_dir: policies/checkpoints/standing
