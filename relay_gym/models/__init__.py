"""The models layer, under the harness and the trainers: saved-model formats and their files.

* :mod:`~relay_gym.models.formats`: the registry of model formats (suffixes, kinds, metadata
  paths, finding and loading a model by a ``--policy`` name);
* :mod:`~relay_gym.models.envelope`: the metadata every format writes and reads, and the
  recipe (from scratch or warm start) it records;
* :mod:`~relay_gym.models.atomic`: the one atomic save (``NAME.partial`` then a rename);
* :mod:`~relay_gym.models.run_folder`: a run folder's model names and the resolver (final,
  else best, else the newest checkpoint that loads); :mod:`~relay_gym.models.folder_lock`: one
  writer per folder;
* the formats: :mod:`~relay_gym.models.sb3` (with :mod:`~relay_gym.models.sb3_policy` and
  :mod:`~relay_gym.models.zoo`), :mod:`~relay_gym.models.torch_actor`,
  :mod:`~relay_gym.models.set_model`;
* :mod:`~relay_gym.models.networks`: the set networks and SB3's set features extractor.

Nothing here imports the harness (:mod:`relay_gym.evaluation`) or the trainers.
"""
