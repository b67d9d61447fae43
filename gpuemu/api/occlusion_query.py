"""ARB_occlusion_query and NV_occlusion_query (one set of query objects): a mixin of
:class:`gpuemu.Context`."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import gl
from ..errors import GLError
from ._common import any_enum_name as _enum_name, gl_command as _gl_command


@dataclass
class _Query:
    """An occlusion query object: its samples-passed count (ARB_occlusion_query 4.1.6A)."""

    name: int
    target: int
    count: int = 0
    active: bool = False


class OcclusionQueryCommands:
    """Occlusion queries (ARB_occlusion_query 4.1.6A, NV_occlusion_query)."""

    # ================================================================== occlusion queries
    def _gen_query_names(self, n: int, what: str) -> np.ndarray:
        if n < 0:
            raise GLError(gl.INVALID_VALUE, f"{what}: negative n")
        start = max([0, *self.queries, *self._reserved_queries]) + 1
        names = np.arange(start, start + n, dtype=np.uint32)
        self._reserved_queries |= {int(v) for v in names}
        return names

    @_gl_command
    def GenQueriesARB(self, n: int) -> np.ndarray:
        """GenQueriesARB(n): n unused query names (objects are created by BeginQueryARB)."""
        return self._gen_query_names(n, "GenQueriesARB")

    GenQueries = GenQueriesARB

    @_gl_command
    def GenOcclusionQueriesNV(self, n: int) -> np.ndarray:
        return self._gen_query_names(n, "GenOcclusionQueriesNV")

    def _delete_queries(self, n: int, ids, what: str) -> None:
        if n < 0:
            raise GLError(gl.INVALID_VALUE, f"{what}: negative n")
        for i in np.ravel(ids)[:n]:
            i = int(i)
            q = self.queries.pop(i, None)
            self._reserved_queries.discard(i)
            if q is not None and q.active:
                # An active query that is deleted ends (its result is never read).
                self._active_query = None

    @_gl_command
    def DeleteQueriesARB(self, n: int, ids) -> None:
        self._delete_queries(n, ids, "DeleteQueriesARB")

    DeleteQueries = DeleteQueriesARB

    @_gl_command
    def DeleteOcclusionQueriesNV(self, n: int, ids) -> None:
        self._delete_queries(n, ids, "DeleteOcclusionQueriesNV")

    @_gl_command
    def IsQueryARB(self, id: int) -> bool:
        """True for names of query objects (a name becomes one at its first BeginQuery)."""
        return int(id) in self.queries

    IsQuery = IsQueryARB
    IsOcclusionQueryNV = IsQueryARB

    def _begin_query(self, target: int, id: int, what: str) -> None:
        if self._active_query is not None:
            raise GLError(gl.INVALID_OPERATION, f"{what}: query "
                          f"{self._active_query.name} is already active")
        if int(id) == 0:
            raise GLError(gl.INVALID_OPERATION, f"{what}: id 0 is not a query name")
        q = self.queries.get(int(id))
        if q is None:
            q = self.queries[int(id)] = _Query(int(id), target)
        q.count = 0
        q.active = True
        self._active_query = q

    def _end_query(self, what: str) -> None:
        if self._active_query is None:
            raise GLError(gl.INVALID_OPERATION, f"{what}: no query is active")
        self._active_query.active = False
        self._active_query = None

    @_gl_command
    def BeginQueryARB(self, target: int, id: int) -> None:
        """BeginQueryARB(SAMPLES_PASSED_ARB, id): reset the query's count; every fragment
        that passes the depth test until EndQueryARB adds one."""
        if target != gl.SAMPLES_PASSED_ARB:
            raise GLError(gl.INVALID_ENUM, f"BeginQueryARB: target {_enum_name(target)}")
        self._begin_query(target, id, "BeginQueryARB")

    BeginQuery = BeginQueryARB

    @_gl_command
    def EndQueryARB(self, target: int) -> None:
        if target != gl.SAMPLES_PASSED_ARB:
            raise GLError(gl.INVALID_ENUM, f"EndQueryARB: target {_enum_name(target)}")
        self._end_query("EndQueryARB")

    EndQuery = EndQueryARB

    @_gl_command
    def BeginOcclusionQueryNV(self, id: int) -> None:
        """BeginOcclusionQueryNV(id) (NV_occlusion_query): the same objects and counting."""
        self._begin_query(gl.SAMPLES_PASSED_ARB, id, "BeginOcclusionQueryNV")

    @_gl_command
    def EndOcclusionQueryNV(self) -> None:
        self._end_query("EndOcclusionQueryNV")

    def _query_result(self, id: int, pname: int, result: int, available: int,
                      what: str) -> int:
        q = self.queries.get(int(id))
        if q is None:
            raise GLError(gl.INVALID_OPERATION, f"{what}: {id} is not a query object")
        if q.active:
            raise GLError(gl.INVALID_OPERATION, f"{what}: query {id} is active")
        if pname == result:
            return int(q.count)
        if pname == available:
            # Every command has completed when it returns: results are always available.
            return 1
        raise GLError(gl.INVALID_ENUM, f"{what}: pname {_enum_name(pname)}")

    @_gl_command
    def GetQueryObjectuivARB(self, id: int, pname: int) -> int:
        """QUERY_RESULT_ARB (the samples-passed count) or QUERY_RESULT_AVAILABLE_ARB."""
        return self._query_result(id, pname, gl.QUERY_RESULT_ARB,
                                  gl.QUERY_RESULT_AVAILABLE_ARB, "GetQueryObjectuivARB")

    GetQueryObjectivARB = GetQueryObjectuivARB
    GetQueryObjectuiv = GetQueryObjectiv = GetQueryObjectuivARB

    @_gl_command
    def GetOcclusionQueryuivNV(self, id: int, pname: int) -> int:
        """PIXEL_COUNT_NV or PIXEL_COUNT_AVAILABLE_NV."""
        return self._query_result(id, pname, gl.PIXEL_COUNT_NV, gl.PIXEL_COUNT_AVAILABLE_NV,
                                  "GetOcclusionQueryuivNV")

    GetOcclusionQueryivNV = GetOcclusionQueryuivNV

    #: QUERY_COUNTER_BITS_ARB / PIXEL_COUNTER_BITS_NV.
    QUERY_COUNTER_BITS = 32

    @_gl_command
    def GetQueryivARB(self, target: int, pname: int) -> int:
        if target != gl.SAMPLES_PASSED_ARB:
            raise GLError(gl.INVALID_ENUM, f"GetQueryivARB: target {_enum_name(target)}")
        if pname == gl.CURRENT_QUERY_ARB:
            return 0 if self._active_query is None else self._active_query.name
        if pname == gl.QUERY_COUNTER_BITS_ARB:
            return self.QUERY_COUNTER_BITS
        raise GLError(gl.INVALID_ENUM, f"GetQueryivARB: pname {_enum_name(pname)}")

    GetQueryiv = GetQueryivARB
