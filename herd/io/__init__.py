"""What a run reads and writes besides its models, below the policies: imports nothing else of herd.

- `herd.io.checkpoint`: run-folder checkpoints (save, find, load, config checks, RNG states);
- `herd.io.ship`: shipped checkpoints slimmed to what evaluation reads (`python -m herd.io.ship FOLDER`);
- `herd.io.progress`: progress bars for a terminal and for a log file;
- `herd.io.threads`: torch's CPU threads, as `run.threads` and as every CLI's `--threads` option;
- `herd.io.run_names`: run folder names (safe to pass back to Hydra; the old spelling still found);
- `herd.io.override_typos`: a Hydra CLI's override of a key the config lacks, named with the closest ones.
"""
