backend: csv  # csv | wandb | tensorboard | none
