"""Materials, one file each as in Radiance's rt/: normal.py (plastic, metal:
rt/normal.c), light.py (light, glow: rt/source.c m_light)."""
