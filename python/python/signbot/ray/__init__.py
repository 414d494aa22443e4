"""signbot's jobs on Ray.

* :mod:`signbot.ray.retarget`: a Ray Data job retargeting a folder of clips across a cluster
  (``python -m signbot.ray.retarget --input DIR --output DIR``).
* :mod:`signbot.ray.train_workers`: the rollout workers of ``signbot train --ray ADDRESS`` as
  Ray actors, each holding a vectorized environment and stepping it for the learner in
  ``signbot train`` (started by it; not run by hand).

On a cluster: install the signbot wheel on every node (``pip install signbot-*.whl``), start
the head with ``ray start --head`` and each worker with ``ray start --address HEAD:6379``, and
pass ``--address auto`` (on a node of the cluster) or ``--address ray://HEAD:10001``.
"""
