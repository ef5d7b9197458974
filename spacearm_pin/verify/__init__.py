"""Verification of hand-derived dynamics against Pinocchio (harness, reports, diagnosis)."""
