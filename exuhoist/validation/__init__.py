"""Validation notebooks and the independent references they compare exuhoist with."""
