"""Controllers, training and evaluation for LimBridge-v0 (see agents/README.md).

- ``agents.controllers``: ``Passive``, ``Skyhook``, ``GapPD`` (``predict`` like SB3 models)
- ``agents.policy``: ``TrainedPolicy`` (a run folder's model) and the observation pipeline
- ``python -m agents.train``, ``python -m agents.evaluate``, ``python -m agents.tune``
"""
