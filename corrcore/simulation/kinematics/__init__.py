"""Kinematics of the wheel-rail contact: creepages from the wheelset and track states (the railhead
rows are the track's: corrcore.track.rail.railhead_rows)."""

from corrcore.simulation.kinematics.creepage import ContactFrame, WheelRows, contact_frame, creepages, wheel_rows

__all__ = ["ContactFrame", "WheelRows", "contact_frame", "creepages", "wheel_rows"]
