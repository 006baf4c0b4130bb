"""Ambient light (-ab > 0): hemisphere sampling at diffuse hits
(hemisphere.py, Radiance's ambcomp.c), and the parallel irradiance cache:
its records (records.py), their lookup (cache.py, multambient.py), their
locations (kmeans.py) and its building (irradiance.py)."""
