"""Training loops (Double DQN, the diffusion trainer) and the run folders they write.

Importing it registers the config resolvers of herd.training.run_folder (`herd_run_folder`,
`herd_diffusion_checkpoint`), so a config that uses them resolves wherever a trainer or its checks run.
"""

from herd.training.run_folder import register as _register_resolvers

_register_resolvers()
