"""Rerun recordings of passages and episodes (needs the ``logging`` extra: rerun-sdk 0.41).

``record_results(results, path)`` writes a passive passage (``limenv.sim.Results``);
``RerunRecorder(env, path_or_dir)`` records the episodes of a Gymnasium environment.
Open a file with ``rerun PATH``.
"""

from limenv.logging.recorder import ENV_VAR, EpisodeRecorder, RerunRecorder, recording_enabled
from limenv.logging.recording import (
    DEFAULT_MAGNIFY,
    DEFAULT_SCENE_RATE,
    TIMELINE,
    read_series,
    record_results,
)

__all__ = ["DEFAULT_MAGNIFY", "DEFAULT_SCENE_RATE", "ENV_VAR", "TIMELINE", "EpisodeRecorder",
           "RerunRecorder", "read_series", "record_results", "recording_enabled"]
