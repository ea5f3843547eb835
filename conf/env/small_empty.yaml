# 10 x 5 m room, 10 boxes, no obstacles.
defaults:
  - _world
  - _self_

layout: small_empty
