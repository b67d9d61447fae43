"""The GL entry points of the fragment extensions of 2002, as mixins of :class:`gpuemu.Context`.

One module per extension family, each a mixin with its state and its commands:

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
