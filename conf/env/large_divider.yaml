# 10 x 10 m room, 20 boxes, an 8 m divider from the right wall.
defaults:
  - _world
  - _self_

layout: large_divider
