# CPU-sized U-Net Q-network (herd/models/lite_qnet.py; candidates and timings in experiments/qnet_lite_design.md).
name: lite
kwargs:
  stem: 8  # stride-8 patch conv: 96x96 -> 12x12
  widths: [32, 32, 64]  # channels at 12x12, 6x6, 3x3
  blocks: [0, 1, 1]  # residual blocks per level
  head: shuffle  # 64 channels pixel-shuffled back to 96x96: a Q-value per pixel
