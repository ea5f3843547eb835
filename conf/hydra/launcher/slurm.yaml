# SLURM through submitit (pip install -e '.[sweep]'): each sweep job is one task of a SLURM job array.
#   python -m herd.train -m hydra/launcher=slurm +experiment=herd seed=0,1,2 run.max_wall_minutes=225
#   python -m herd.train -m hydra/launcher=slurm hydra.launcher.partition=gpu hydra.launcher.timeout_min=600 ...
# Every job writes to the folder the single command with its overrides uses (runs/<name>/<overrides>),
# so a job that is requeued (preemption, or a timeout while max_num_timeout lasts) or submitted again
# resumes from that folder's last checkpoint. Progress after that checkpoint (run.checkpoint_every) is
# redone, so set run.max_wall_minutes a little below timeout_min (225 for 240: submitit signals
# signal_delay_s before the limit, and the trainer stops at the next episode end; the final evaluation
# also needs time): the job then checkpoints and ends on its own, unfinished, and the same command
# submitted again continues every unfinished job (finished ones only show their results).
# The command waits on the login node until all jobs end (run it in tmux/screen; the jobs do not
# depend on it). submitit writes each job's stdout/stderr and pickles to runs/.submitit/<job id>/.
defaults:
  - submitit_slurm

timeout_min: 240  # the job's time limit (sbatch --time)
cpus_per_task: 8  # env workers and torch threads (pass run.threads=8: torch's default may count the whole node)
gpus_per_node: 1  # 0: a CPU job (device=auto then trains on the CPU)
tasks_per_node: 1  # one training process per job: herd.train is not a distributed program
nodes: 1
mem_gb: 32
partition: ${oc.env:HERD_SLURM_PARTITION,null}  # or hydra.launcher.partition=NAME; null: the cluster default
account: ${oc.env:HERD_SLURM_ACCOUNT,null}  # or hydra.launcher.account=NAME; null: your default
# qos: normal
# constraint: a100
# additional_parameters: {mail-type: END}  # any other sbatch option, without the leading --
signal_delay_s: 120  # submitit's USR2 this many seconds before timeout_min: it requeues the job
max_num_timeout: 3  # requeue a timed-out job up to 3 times (it resumes from its last checkpoint)
array_parallelism: 64  # at most this many jobs of the sweep run at once
