# submitit on this machine: the SLURM launcher's code path (pickled jobs, submitit's job folder, its
# timeout) without a cluster, to try a sweep before submitting it, or for a workstation.
#   python -m herd.train -m hydra/launcher=local +experiment=sam seed=0,1
# All jobs start at once, each in its own process (cpus_per_task and mem_gb are not enforced here;
# pass run.threads=1 when they share few cores); they write to the same run folders as the single
# command with their overrides (runs/<name>/<overrides>), so they resume what is there. Job logs go
# (their stdout/stderr: the command itself prints only the job list) to runs/.submitit/<job id>/.
# For many jobs on few cores prefer hydra/launcher=joblib: n_jobs bounds how many run together.
defaults:
  - submitit_local

timeout_min: 60  # submitit kills a job after this many minutes (run.max_wall_minutes stops it cleanly)
gpus_per_node: 0  # GPUs per job: CUDA_VISIBLE_DEVICES=0..N-1 (0 hides them: device=auto trains on the CPU)
