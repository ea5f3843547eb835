# 10 x 5 m room, 10 boxes, 1-2 columns of 1 x 1 m.
defaults:
  - _world
  - _self_

layout: small_columns
