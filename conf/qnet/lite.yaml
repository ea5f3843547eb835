# CPU-sized U-Net Q-network (herd/models/lite_qnet.py; candidates, timings and the learning comparison
# that picked this one in experiments/qnet_lite_design.md).
name: lite
kwargs:
  stem: 4  # stride-4 patch conv: 96x96 -> 24x24 (the paper network's feature resolution)
  widths: [16, 32, 64]  # channels at 24x24, 12x12, 6x6
  blocks: [0, 1, 1]  # residual blocks per level
  head: shuffle  # 16 channels pixel-shuffled back to 96x96: a Q-value per pixel
