# Root config. Choose groups on the command line (`env=large_columns reward=herd seed=3`) and recipes
# with `+experiment=NAME` (experiment is deliberately not in the defaults list).
defaults:
  - env: small_empty
  - reward: sam
  - _self_

seed: 0  # first env reset seed; parallel workers take the next seeds of TorchRL's seed chain
