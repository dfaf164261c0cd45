"""Guiding from real pixels: star detection, centroids, and a PHD2-style guiding loop."""
