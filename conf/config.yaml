# Root config. Choose groups on the command line (`env=large_columns reward=herd seed=3`) and recipes
# with `+experiment=NAME` (experiment is deliberately not in the defaults list).
defaults:
  - env: small_empty
  - reward: sam
  - qnet: lite
  - trainer: dqn
  - run: default
  - logger: csv
  - _self_

name: default  # experiment name: the first part of the run folder
seed: 0  # first env reset seed; parallel workers take the next seeds of TorchRL's seed chain
device: auto  # auto | cpu | cuda
policy:  # what this run's checkpoints act as, rebuilt by herd.policies.registry (recorded in config.json)
  type: spatial_q  # spatial_q: the greedy spatial Q actor with the env's low level
  checkpoints:  # component -> checkpoint folder, for parts trained by another run (null or empty: this run's own)
    qnet: null  # e.g. policy.type=q_diffusion with +experiment=diffusion: the Q-network that picks the goals
    diffusion: null  # HeRD and only_diffusion: the diffusion low level (their experiments set a default)
eval:
  layouts: [small_empty]  # evaluated after training, N greedy episodes each on fixed seeds
  episodes: 20
  seed: 1  # the reference protocol: one RandomState(1) stream per layout, its first reset skipped
  videos: 1  # episodes per layout written to video (0: none): GIFs in the eval folder
  # also send them to the run's logger (TorchRL VideoRecorder; wandb/TensorBoard need moviepy); off by default:
  # the CSV logger stores each as raw uint8 tensors (about 50 MB), while the GIFs are in eval/*/videos/
  log_videos: false
  baselines: []  # also evaluate these on the same seeds: random
  overwrite: false  # a re-run shows the results already in eval/step_XXXXXXXX/ (true: evaluates again)
  workers: auto  # processes playing the episodes, also the periodic evaluation's (auto: one per core; 1: serial)

hydra:
  job:
    chdir: false
    config:
      override_dirname:
        kv_sep: "="
        item_sep: ","
        # the keys that do not change what a run computes (run.threads does: it names the run); a finished
        # run given a larger trainer.total_steps resumes in its folder and trains on; run.name is the folder
        exclude_keys: [logger, device, run.progress_bar, run.max_wall_minutes, run.log_every, run.name,
          trainer.total_steps, eval.layouts, eval.episodes, eval.seed, eval.videos, eval.log_videos,
          eval.baselines, eval.overwrite, eval.workers]
  # Deterministic run folders per experiment and overrides: a resubmitted job finds its checkpoints.
  # A multirun job lands in the very folder of the single command with the same overrides
  # (sweep.dir/sweep.subdir = run.dir), so a sweep resumes single runs and vice versa. Hydra resolves
  # both keys per job (${name} is that job's experiment); the sweep itself writes runs/multirun.yaml
  # (the last sweep's config) and, with a submitit launcher, its job logs under runs/.submitit/.
  # The folder name is run.name if given, else the task overrides outside exclude_keys, canonical and sorted,
  # abbreviated with a hash past 64 bytes (herd/io/run_names.py; the full overrides are in its run.json):
  # as typed, Hydra would spell a sweep job's overrides differently from the single command's. It is safe to
  # pass back unquoted (runs/sam/experiment-sam__seed-0: no `=`, `,` or `+`); a folder of the old spelling
  # (runs/sam/+experiment=sam,seed=0) is kept where it exists, so its run resumes (herd/training/run_folder.py).
  run:
    dir: runs/${name}/${herd_run_folder:runs/${name},${hydra:overrides.task},${hydra:job.config.override_dirname.exclude_keys}}
  sweep:
    dir: runs
    subdir: ${name}/${herd_run_folder:${hydra:sweep.dir}/${name},${hydra:overrides.task},${hydra:job.config.override_dirname.exclude_keys}}
