"""NV_vertex_program's commands (program objects, parameters, matrix tracking, vertex state
programs, the generic attributes and their arrays, their queries): a mixin of
:class:`gpuemu.Context`."""
from __future__ import annotations

import numpy as np

from .. import gl
from ..errors import GLError
from ..pipeline.limits import MAX_TEXTURE_UNITS, NUM_ATTRIBS, NUM_PARAMS
from ..vp import tracking
from ._common import any_enum_name as _enum_name, gl_command as _gl_command, \
    inside_begin as _inside_begin


class VertexProgramCommands:
    """NV_vertex_program (VP 2.14, 5.7, 6.1.13)."""

    # NV_vertex_program attributes
    def _attr_index(self, index: int) -> int:
        if not 0 <= int(index) < NUM_ATTRIBS:
            raise GLError(gl.INVALID_VALUE, f"VertexAttribNV: index {index} not in 0..15")
        return int(index)

    @_gl_command
    @_inside_begin
    def VertexAttrib1fNV(self, index, x) -> None:
        self._set_attr(self._attr_index(index), (x,))

    @_gl_command
    @_inside_begin
    def VertexAttrib2fNV(self, index, x, y) -> None:
        self._set_attr(self._attr_index(index), (x, y))

    @_gl_command
    @_inside_begin
    def VertexAttrib3fNV(self, index, x, y, z) -> None:
        self._set_attr(self._attr_index(index), (x, y, z))

    @_gl_command
    @_inside_begin
    def VertexAttrib4fNV(self, index, x, y, z, w) -> None:
        self._set_attr(self._attr_index(index), (x, y, z, w))

    @_gl_command
    @_inside_begin
    def VertexAttrib4fvNV(self, index, v) -> None:
        self._set_attr(self._attr_index(index), np.asarray(v)[:4])

    @_gl_command
    @_inside_begin
    def VertexAttrib4ubNV(self, index, x, y, z, w) -> None:
        self._set_attr(self._attr_index(index), np.array([x, y, z, w], np.float64) / 255.0)

    VertexAttrib1dNV, VertexAttrib2dNV, VertexAttrib3dNV, VertexAttrib4dNV = (
        VertexAttrib1fNV, VertexAttrib2fNV, VertexAttrib3fNV, VertexAttrib4fNV)
    VertexAttrib4dvNV = VertexAttrib4fvNV

    @_gl_command
    def VertexAttribPointerNV(self, index, size, type, stride, pointer) -> None:
        i = self._attr_index(index)
        a = self._check_pointer("VertexAttribPointerNV", size, type, stride, pointer,
                                (1, 2, 3, 4), (gl.SHORT, gl.FLOAT, gl.DOUBLE, gl.UNSIGNED_BYTE))
        if type == gl.UNSIGNED_BYTE and size != 4:
            raise GLError(gl.INVALID_OPERATION, "VertexAttribPointerNV: UNSIGNED_BYTE needs "
                          "size 4")
        self.attrib_arrays[i] = self._keep_enable(self.attrib_arrays[i], a)

    # ================================================================== NV_vertex_program
    def _vp_enabled(self) -> bool:
        return gl.VERTEX_PROGRAM_NV in self.enables

    @_gl_command
    def GenProgramsNV(self, n: int) -> np.ndarray:
        if n < 0:
            raise GLError(gl.INVALID_VALUE, "GenProgramsNV: negative n")
        start = max([0, *self.programs, *self._reserved_programs]) + 1
        names = np.arange(start, start + n, dtype=np.uint32)
        self._reserved_programs |= {int(v) for v in names}
        return names

    @_gl_command
    def LoadProgramNV(self, target: int, id: int, len: int, program) -> None:
        """LoadProgramNV(target, id, len, program): program is a str or bytes."""
        from .. import vp
        from ..diagnostics import ProgramError

        if target not in (gl.VERTEX_PROGRAM_NV, gl.VERTEX_STATE_PROGRAM_NV):
            raise GLError(gl.INVALID_ENUM, f"LoadProgramNV: target {_enum_name(target)}")
        if int(id) == 0:
            raise GLError(gl.INVALID_VALUE, "LoadProgramNV: id 0 is reserved")
        text = program.decode("ascii") if isinstance(program, (bytes, bytearray)) else str(program)
        text = text[:int(len)]
        try:
            prog = vp.assemble(text, source=f"<program {int(id)}>")
        except ProgramError as e:
            self.program_error = e
            self.program_error_position = getattr(e, "position", 0)
            raise GLError(gl.INVALID_OPERATION, f"LoadProgramNV: {e}") from None
        is_state = bool(prog.program.is_state_program)
        if (target == gl.VERTEX_STATE_PROGRAM_NV) != is_state:
            raise GLError(gl.INVALID_OPERATION,
                          "LoadProgramNV: the program header does not match the target")
        old = self.programs.get(int(id))
        if old is not None and old[0] != target:
            raise GLError(gl.INVALID_OPERATION,
                          f"LoadProgramNV: id {id} holds a program of another target")
        self.program_error_position = -1
        self.programs[int(id)] = (target, prog)

    @_gl_command
    def BindProgramNV(self, target: int, id: int) -> None:
        if target != gl.VERTEX_PROGRAM_NV:
            raise GLError(gl.INVALID_ENUM, f"BindProgramNV: target {_enum_name(target)}")
        p = self.programs.get(int(id))
        if p is not None and p[0] != gl.VERTEX_PROGRAM_NV:
            raise GLError(gl.INVALID_OPERATION, "BindProgramNV: not a vertex program")
        self.bound_program = int(id)

    @_gl_command
    def DeleteProgramsNV(self, n: int, ids) -> None:
        for i in np.ravel(ids)[:n]:
            self.programs.pop(int(i), None)
            if self.bound_program == int(i):
                self.bound_program = 0

    @_gl_command
    def IsProgramNV(self, id: int) -> bool:
        return int(id) in self.programs

    def _param_index(self, index, count=1) -> int:
        if not (0 <= int(index) and int(index) + count <= NUM_PARAMS):
            raise GLError(gl.INVALID_VALUE, f"ProgramParameter: index {index} beyond 95")
        for i in range(int(index), int(index) + count):
            if i // 4 in self.tracking:
                raise GLError(gl.INVALID_OPERATION,
                              f"ProgramParameter: c[{i}] is tracking a matrix")
        return int(index)

    @_gl_command
    def ProgramParameter4fNV(self, target, index, x, y, z, w) -> None:
        if target != gl.VERTEX_PROGRAM_NV:
            raise GLError(gl.INVALID_ENUM, f"ProgramParameterNV: target {_enum_name(target)}")
        i = self._param_index(index)
        self.params[i] = np.asarray([x, y, z, w], np.float64).astype(np.float32)

    ProgramParameter4dNV = ProgramParameter4fNV

    @_gl_command
    def ProgramParameter4fvNV(self, target, index, v) -> None:
        self.ProgramParameter4fNV.__wrapped__(self, target, index, *np.ravel(v)[:4])

    ProgramParameter4dvNV = ProgramParameter4fvNV

    @_gl_command
    def ProgramParameters4fvNV(self, target, index, num, v) -> None:
        if target != gl.VERTEX_PROGRAM_NV:
            raise GLError(gl.INVALID_ENUM, f"ProgramParameters4fvNV: {_enum_name(target)}")
        i = self._param_index(index, int(num))
        self.params[i:i + int(num)] = np.asarray(v, np.float64).reshape(-1)[:4 * int(num)] \
            .reshape(int(num), 4).astype(np.float32)

    ProgramParameters4dvNV = ProgramParameters4fvNV

    @_gl_command
    def TrackMatrixNV(self, target, address, matrix, transform) -> None:
        """TrackMatrixNV (VP §2.14.5, FAITHFULNESS 30): rows of the transformed matrix go to
        c[address..address+3] and follow every change of the matrix."""
        if target != gl.VERTEX_PROGRAM_NV:
            raise GLError(gl.INVALID_ENUM, f"TrackMatrixNV: target {_enum_name(target)}")
        if int(address) % 4 or not 0 <= int(address) < NUM_PARAMS:
            raise GLError(gl.INVALID_VALUE, "TrackMatrixNV: address must be a multiple of 4")
        mats = (gl.NONE, gl.MODELVIEW, gl.PROJECTION, gl.TEXTURE, gl.MODELVIEW_PROJECTION_NV,
                *range(gl.MATRIX0_NV, gl.MATRIX0_NV + 8))
        if matrix not in mats and not (gl.TEXTURE0 <= matrix < gl.TEXTURE0 + MAX_TEXTURE_UNITS):
            raise GLError(gl.INVALID_ENUM, f"TrackMatrixNV: matrix {_enum_name(matrix)}")
        if transform not in (gl.IDENTITY_NV, gl.INVERSE_NV, gl.TRANSPOSE_NV,
                             gl.INVERSE_TRANSPOSE_NV):
            raise GLError(gl.INVALID_ENUM, f"TrackMatrixNV: transform {_enum_name(transform)}")
        slot = int(address) // 4
        if matrix == gl.NONE:
            self.tracking.pop(slot, None)      # the last values stay in c[] (item 30)
            return
        if matrix == gl.TEXTURE:
            # TEXTURE tracks the active unit's texture matrix at the time of the call.
            self._fixed_unit("TrackMatrixNV(TEXTURE)")
            matrix = gl.TEXTURE0 + self.active_texture
        self.tracking[slot] = (int(matrix), int(transform))
        self._refresh_tracking()

    def _tracked_matrix(self, matrix: int) -> np.ndarray:
        m = self.matrices
        if matrix == gl.MODELVIEW:
            return m.modelview.top
        if matrix == gl.PROJECTION:
            return m.projection.top
        if matrix == gl.MODELVIEW_PROJECTION_NV:
            return tracking.modelview_projection(m.modelview.top, m.projection.top)
        if gl.TEXTURE0 <= matrix < gl.TEXTURE0 + MAX_TEXTURE_UNITS:
            return m.texture[matrix - gl.TEXTURE0].top
        return m.program[matrix - gl.MATRIX0_NV].top

    def _refresh_tracking(self) -> None:
        # gpuemu.vp.tracking owns the tracked-matrix arithmetic (float64 inverse from the
        # float32 matrix, rounded once; NaN rows for a singular one), shared with its
        # ParameterFile, so the context and the standalone VP layer agree bit for bit.
        for slot, (matrix, transform) in self.tracking.items():
            self.params[4 * slot:4 * slot + 4] = tracking.tracked_rows(
                self._tracked_matrix(matrix), transform)

    @_gl_command
    def ExecuteProgramNV(self, target, id, params) -> None:
        """Run a vertex state program (VSP1.0) with v[0] = params; it may write c[]."""
        if target != gl.VERTEX_STATE_PROGRAM_NV:
            raise GLError(gl.INVALID_ENUM, f"ExecuteProgramNV: target {_enum_name(target)}")
        p = self.programs.get(int(id))
        if p is None or p[0] != gl.VERTEX_STATE_PROGRAM_NV:
            raise GLError(gl.INVALID_OPERATION, f"ExecuteProgramNV: {id} is not a state program")
        prog = p[1]
        if any(int(i) // 4 in self.tracking for i in prog.written_params):
            raise GLError(gl.INVALID_OPERATION,
                          "ExecuteProgramNV: the program writes a tracked register")
        v0 = np.asarray(params, np.float64).reshape(4)
        self.params[:] = prog.execute(self.params, v0, engine=self._staged_engine)

    def _run_program(self, prog, inputs: dict, outputs) -> dict:
        """gpuemu.vp: attributes by number, c[] as (96, 4) float32; only ``outputs`` are
        computed (dead-code elimination in the program)."""
        return prog.run(inputs, self.params, engine=self._staged_engine, outputs=outputs,
                        modelview=self.matrices.modelview.top,
                        projection=self.matrices.projection.top)

    @_gl_command
    def GetProgramParameterfvNV(self, target, index, pname) -> np.ndarray:
        if target != gl.VERTEX_PROGRAM_NV or pname != gl.PROGRAM_PARAMETER_NV:
            raise GLError(gl.INVALID_ENUM, "GetProgramParameterfvNV: target or pname")
        if not 0 <= int(index) < NUM_PARAMS:
            raise GLError(gl.INVALID_VALUE, f"GetProgramParameterfvNV: index {index}")
        return self.params[int(index)].copy()

    @_gl_command
    def GetTrackMatrixivNV(self, target, address, pname) -> int:
        if target != gl.VERTEX_PROGRAM_NV:
            raise GLError(gl.INVALID_ENUM, "GetTrackMatrixivNV: target")
        if int(address) % 4 or not 0 <= int(address) < NUM_PARAMS:
            raise GLError(gl.INVALID_VALUE, "GetTrackMatrixivNV: address")
        matrix, transform = self.tracking.get(int(address) // 4, (gl.NONE, gl.IDENTITY_NV))
        if pname == gl.TRACK_MATRIX_NV:
            return matrix
        if pname == gl.TRACK_MATRIX_TRANSFORM_NV:
            return transform
        raise GLError(gl.INVALID_ENUM, f"GetTrackMatrixivNV: pname {_enum_name(pname)}")

    @_gl_command
    def GetVertexAttribfvNV(self, index, pname) -> np.ndarray:
        i = self._attr_index(index)
        if pname != gl.CURRENT_ATTRIB_NV:
            raise GLError(gl.INVALID_ENUM, f"GetVertexAttribfvNV: pname {_enum_name(pname)}")
        if i == 0:
            raise GLError(gl.INVALID_OPERATION, "GetVertexAttribfvNV: attribute 0 has no "
                          "current value to query (VP §2.14.1.1)")
        return self.current[i].copy()
