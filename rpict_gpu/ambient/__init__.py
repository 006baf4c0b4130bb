"""Ambient light (-ab > 0): hemisphere sampling at diffuse hits
(hemisphere.py, Radiance's ambcomp.c) and, to come, the irradiance cache."""
