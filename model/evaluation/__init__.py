"""Evaluation: GraspNet-style AP, peers on the same views, ablations and a simulated robot (issue #7).

One module per stage: ``scene_model`` (what the scorers check grasps against), ``graspnet_adapter``
(graspnetAPI's own scorer), ``scorer`` (the fast own scorer), ``ap`` (Precision@k and AP),
``methods`` (ours and the peers behind one signature), ``benchmark`` (views -> CSV),
``simulation`` (the PyBullet grasping experiment), ``report`` (tables and plots) and
``__main__`` (the one command).
"""
