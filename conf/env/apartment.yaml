# 10 x 10 m room, 20 boxes, furniture (couch, TV, coffee table, counters) as static rectangles, no corner
# fillets: the HeRD authors' later layout (herd/world/layout.py APARTMENT_FURNITURE). No policy was trained in it.
defaults:
  - _world
  - _self_

layout: apartment
