"""The Gymnasium environments: ``QuadTrot-v0`` (:mod:`.quadtrot`) and its native vector batch
(:mod:`.vector`), the closed-loop ``QuadCPG-v0`` (:mod:`.quadcpg`) and its batch
(:mod:`.quadcpg_vector`), and the Stable-Baselines3 ``VecEnv`` adapter (:mod:`.sb3`, needs the
``rl`` extra)."""
