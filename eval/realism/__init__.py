"""Realism of synthetic frames measured against real photos at matched scale: FWD, a classifier test, statistics."""
