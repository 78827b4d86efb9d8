"""Evaluation of uav-crowd: the in-process episode runner and the batch evaluator (Section 5)."""
