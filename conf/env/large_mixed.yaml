# Training mix: each reset draws large_columns or large_divider.
defaults:
  - _world
  - _self_

layout: large_mixed
