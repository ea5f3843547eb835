# The reference's generalized training room as committed (reference quirk 4): each reset draws the
# large_columns or large_divider obstacle rules, in a 10 x 5 m room with 10 boxes.
defaults:
  - _world
  - _self_

layout: small_mixed
