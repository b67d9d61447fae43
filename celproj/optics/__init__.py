"""Optics of a volume: transfer functions (:mod:`.transfer`), the optical models and their
segment integrals (:mod:`.optical`), and pre-integration tables (:mod:`.preintegration`).
Pure NumPy/Numba in float64; docs/celproj_data.md."""
