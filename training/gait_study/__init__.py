"""The gait study of issue 12: ``python -m training.gait_study --out DIR [--quick]``."""
