# CPU-sized U-Net Q-network (herd/models/lite_qnet.py; design notes in experiments/qnet_lite_design.md).
name: lite
