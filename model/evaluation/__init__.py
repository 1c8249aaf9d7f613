"""Evaluation: GraspNet-style AP, peers on the same views, ablations and a simulated robot.

By role:

* ``ap/``: the AP benchmark. ``scene_model`` (what the scorers check grasps against),
  ``graspnet_adapter`` (graspnetAPI's own scorer), ``scorer`` (the fast own scorer), ``precision``
  (Precision@k and AP) and ``benchmark`` (views -> predictions -> per-view scores, as files);
* ``peers/``: ours and the peers behind one signature, declared once in ``peers.PEERS``;
* ``robot/``: the floating-gripper grasping experiment in PyBullet (``simulation``); the Jaco2 arm
  experiment drives the client's adapter, so it lives outside the core, in ``tools/robot``;
* ``ablation``, ``world_figures``, ``refine_sweep``: the studies; ``report`` (tables and plots from
  the CSV files), ``records`` (append-only logs) and ``__main__`` (the one command).
"""
