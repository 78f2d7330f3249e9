"""Convex baseline: Scherer–Gahinet–Chilali multi-objective LMI synthesis."""
