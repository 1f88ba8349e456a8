"""Task-oriented grasping with RL (thesis chapter 6): grasp targets from human demonstrations,
synergy action heads, the operational space controller, the recurrent policy and PPO wiring."""
