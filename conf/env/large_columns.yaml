# 10 x 10 m room, 20 boxes, 1-7 columns of 1 x 1 m.
defaults:
  - _world
  - _self_

layout: large_columns
