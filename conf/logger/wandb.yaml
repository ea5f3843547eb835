backend: wandb
project: herd
mode: offline  # offline by default; `logger.mode=online` once you are logged in
