"""Loads on a fibre: aerodynamic drag (:mod:`vortexfiber.loads.drag`) and others."""
