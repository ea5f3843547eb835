# 10 x 10 m room, 20 boxes, no obstacles (the demonstration room).
defaults:
  - _world
  - _self_

layout: large_empty
