"""The Gymnasium environments: ``QuadTrot-v0`` (:mod:`.quadtrot`), its native vector batch
(:mod:`.vector`) and the Stable-Baselines3 ``VecEnv`` adapter (:mod:`.sb3`, needs the ``rl``
extra)."""
