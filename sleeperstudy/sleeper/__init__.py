"""The PFM sleeper outside the kernels.

Imports go one way: ``mesh`` <- ``mesh_io``; ``mesh`` <- ``stiffness`` (link stiffness, network
matrix, static solve, time-step stiffness) <- ``model`` (SleeperModel in a ballast scene, contact
record, railhead loads, coupled runner) <- ``standalone`` (the sleeper alone) <- ``calibrate``
(the cantilevers); ``persist`` and ``remesh`` build on ``model``, ``measure`` on ``mesh``, and
``profile_shape`` is plain numpy. The thesis defaults come from ``config.models``.
"""
