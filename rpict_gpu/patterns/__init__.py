"""Patterns: Radiance's calc language compiled to Warp (calcgen), its library (builtins), a scene's
brightfunc/colorfunc rows and their generated module (table), and standalone evaluation (evaluate)."""
