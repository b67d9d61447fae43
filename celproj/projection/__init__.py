"""The cell projection: Weiler, Kraus & Ertl's view-independent method on the emulated GL.

:mod:`.attributes` (the per-vertex arrays, once per mesh), :mod:`.ordering` (MPVO/MPVONC
visibility order), :mod:`.edges` (the edge artifacts and their fix), :mod:`.camera`,
:mod:`.mintex` (the GeForce3 minimum texture), :mod:`.paths` (how each card runs the fragment
stage, including the models' own stages), :mod:`.models` (what each optical model asks of the
pipeline, as data), :mod:`.options` (a render's options, checked) and :mod:`.renderer`
(:class:`~celproj.projection.renderer.Renderer`, :func:`~celproj.projection.renderer.render`).
docs/cell_projection.md.
"""
