"""Trajectory tracking for differential-drive robots with feedforward-feedback control."""
