"""The GL entry points, as mixins of :class:`gpuemu.Context`.

One module per chapter of the GL 1.4 specification: :mod:`.state` (errors, enables, the
``Get*`` table), :mod:`.vertex` (2.6-2.8), :mod:`.transform` (2.10-2.11, TexGen),
:mod:`.rasterization` (3.3-3.6), :mod:`.texturing` (3.8-3.10), :mod:`.per_fragment`
(chapter 4), with :mod:`.vertex_program` (NV_vertex_program), :mod:`.occlusion_query`,
:mod:`.fragment_selection` (which fragment configuration a draw uses) and
:mod:`.draw_snapshot` (the draw-state snapshot handed to the pipeline driver).

The fragment extensions of 2002: one module per extension family, each a mixin with its
state and its commands:

* :mod:`.register_combiners` -- NV_register_combiners, NV_register_combiners2
  (``CombinerParameter*NV``, ``CombinerInputNV``, ``CombinerOutputNV``,
  ``FinalCombinerInputNV``, ``CombinerStageParameterfvNV`` and their queries);
* :mod:`.texture_shader` -- NV_texture_shader / NV_texture_shader2 through
  ``TexEnv*(TEXTURE_SHADER_NV, ...)`` and ``GetTexEnv*``;
* :mod:`.ati_fragment_shader` -- ATI_fragment_shader (``GenFragmentShadersATI`` ..
  ``SetFragmentShaderConstantATI``) and ATI_text_fragment_shader's TEXT_FRAGMENT_SHADER_ATI
  program objects;
* :mod:`.texenv` -- ``GetTexEnv*``, ``GetBooleanv`` and the fog queries of GL 1.4;
* :mod:`.configurations` -- the fragment configuration a draw uses when these extensions are
  enabled (built from the state, cached until a command changes it);
* :mod:`.nvparse` -- the text forms as call sequences (:func:`nvparse`, :func:`calls_of`)
  and the state as text (:func:`state_text`).

docs/gl_entry_points.md lists every entry point with its status.
"""
from __future__ import annotations

from ._common import Call
from .ati_fragment_shader import AtiFragmentShaderCommands
from .configurations import FragmentStateSelection
from .nvparse import calls_of, nvparse, program_calls, state_text, text_form
from .register_combiners import RegisterCombinersCommands
from .texenv import TexEnvCommands
from .texture_shader import TextureShaderCommands

__all__ = ["Call", "AtiFragmentShaderCommands", "FragmentStateSelection",
           "RegisterCombinersCommands", "TexEnvCommands", "TextureShaderCommands",
           "calls_of", "nvparse", "program_calls", "state_text", "text_form"]
