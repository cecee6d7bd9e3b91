"""cgrid.Client: the verbs of cgrid.Case over HTTP, against `cgrid serve`
(docs/serve.md). Standard library and NumPy only; arrays travel as .npy."""

from __future__ import annotations

import io
import json
import urllib.error
import urllib.parse
import urllib.request
from typing import Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from ._lib import STATUS, Error, InputError

ArrayLike = Union[np.ndarray, Sequence[float]]
NPY = "application/x-npy"

# The C status a service error code stands for, so that e.status_name reads
# as it would in process; other 4xx codes are CGRID_ERR_INVALID_ARG.
_STATUS_OF_CODE = {
    "not_found": "CGRID_ERR_NOT_FOUND",
    "no_route": "CGRID_ERR_NOT_FOUND",
    "revision_not_found": "CGRID_ERR_NOT_FOUND",
    "duplicate": "CGRID_ERR_DUPLICATE",
    "not_finite": "CGRID_ERR_NOT_FINITE",
    "out_of_memory": "CGRID_ERR_OUT_OF_MEMORY",
}


def _npy(a: np.ndarray) -> bytes:
    b = io.BytesIO()
    np.save(b, np.ascontiguousarray(a, dtype="<f8"))
    return b.getvalue()


def _service_error(http_status: int, body: bytes) -> Error:
    """cgrid.Error (cgrid.InputError for a 4xx answer) with the service's
    message; e.code is its error code, e.http_status the HTTP status."""
    try:
        err = json.loads(body)["error"]
        code, message = str(err["code"]), str(err["message"])
    except (ValueError, KeyError, TypeError):
        code, message = "http_%d" % http_status, body[:200].decode(errors="replace")
    bad_input = 400 <= http_status < 500
    name = _STATUS_OF_CODE.get(code, "CGRID_ERR_INVALID_ARG" if bad_input else "CGRID_ERR_IO")
    e = (InputError if bad_input else Error)(STATUS[name], message)
    e.code, e.http_status = code, http_status
    return e


def _into(out: Optional[np.ndarray], a: np.ndarray, what: str) -> np.ndarray:
    """a, or a copied into the caller's out= array (as Case writes there)."""
    if out is None:
        return a
    if (not isinstance(out, np.ndarray) or out.dtype != np.float64 or not out.flags.c_contiguous
            or not out.flags.writeable or out.size != a.size):
        raise InputError(STATUS["CGRID_ERR_INVALID_ARG"], f"CGRID_ERR_INVALID_ARG: {what}: out must be "
                         f"a writable C-contiguous float64 array of {a.size} values")
    out.reshape(a.shape)[...] = a
    return out


class Client:
    """A `cgrid serve` service, with the method names and return shapes of
    cgrid.Case, so that a script moves from in process to the service by
    changing the line that makes the object:

    >>> c = cgrid.Client("http://127.0.0.1:8750")   # was cgrid.Case("case.yaml")
    >>> x = c.deform([0.01] * c.ndv)["airfoil"]      # (npts, dim) float64

    deform sets the service's design (a new revision, checked against the
    bounds and `checks:`) and reads every geometry's and point set's
    points at that revision. jvp, vjp and jacobian do not depend on the
    design. Errors answered by the service raise cgrid.Error, a 4xx answer
    cgrid.InputError, with the service's message (``e.code``,
    ``e.http_status``); an unreachable service raises cgrid.Error.
    """

    def __init__(self, url: str, token: Optional[str] = None, *, timeout: float = 60.0):
        """url: the service's base ("http://127.0.0.1:8750"); token: sent as
        `Authorization: Bearer <token>` (`cgrid serve --token-file`);
        timeout: seconds for each request."""
        self.url = url.rstrip("/")
        self._token = token
        self._timeout = timeout
        self._info: Optional[dict] = None
        self.last_revision: Optional[int] = None  # the revision of this client's last deform
        self.info()

    # ---- transport --------------------------------------------------------
    def _call(self, method: str, path: str, body: Optional[bytes] = None, *, ctype: str = "application/json",
              npy: bool = False) -> Tuple[object, Optional[int]]:
        """(answer, Cgrid-Revision or None): the answer as an array when npy,
        else the JSON body parsed."""
        r = urllib.request.Request(self.url + path, data=body, method=method)
        if body is not None:
            r.add_header("Content-Type", ctype)
        r.add_header("Accept", NPY if npy else "application/json")
        if self._token is not None:
            r.add_header("Authorization", "Bearer " + self._token)
        try:
            with urllib.request.urlopen(r, timeout=self._timeout) as f:
                data, rev = f.read(), f.headers.get("Cgrid-Revision")
        except urllib.error.HTTPError as e:
            raise _service_error(e.code, e.read()) from None
        except (urllib.error.URLError, OSError) as e:
            raise Error(STATUS["CGRID_ERR_IO"], f"CGRID_ERR_IO: {method} {self.url}{path}: {e}") from None
        answer = np.load(io.BytesIO(data), allow_pickle=False) if npy else json.loads(data)
        return answer, (int(rev) if rev is not None else None)

    def _path(self, name: str) -> str:
        """The route of geometry or point set `name` (an unknown name goes to
        the geometries, whose 404 names it)."""
        kind = "pointsets" if name in self._pointsets() else "geometries"
        return f"/v1/{kind}/{urllib.parse.quote(name, safe='')}"

    def _pointsets(self) -> List[str]:
        return [p["name"] for p in self._info.get("pointsets", [])]

    # ---- description ------------------------------------------------------
    def info(self) -> dict:
        """GET /v1/info: version, device, grids, geometries, point sets,
        design variables with bounds, revision, limits, stats."""
        self._info, _ = self._call("GET", "/v1/info")
        return self._info

    @property
    def revision(self) -> int:
        """The service's current design revision (0: the zero design)."""
        _, rev = self._call("GET", "/v1/design")
        return rev

    @property
    def device(self) -> str:
        return self._info["device"]

    @property
    def backend(self) -> str:
        return self._info["backend"]

    @property
    def design_variables(self) -> Tuple[str, ...]:
        """Design-variable names in the order of D."""
        return tuple(d["name"] for d in self._info["design_variables"])

    @property
    def ndv(self) -> int:
        return len(self._info["design_variables"])

    @property
    def bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        """(lower, upper) per design variable as read-only arrays, -inf/inf
        where the case sets none (the service's null)."""
        dvs = self._info["design_variables"]
        lo = np.array([-np.inf if d.get("lower") is None else d["lower"] for d in dvs], dtype=np.float64)
        hi = np.array([np.inf if d.get("upper") is None else d["upper"] for d in dvs], dtype=np.float64)
        lo.flags.writeable = hi.flags.writeable = False
        return lo, hi

    @property
    def geometries(self) -> Dict[str, Tuple[int, int]]:
        """{name: (npts, dim)} of the case's geometries, then the point sets."""
        out = {g["name"]: (int(g["points"]), int(g["dim"])) for g in self._info["geometries"]}
        for p in self._info.get("pointsets", []):
            out[p["name"]] = (int(p["points"]), int(p["dim"]))
        return out

    def _D(self, D: ArrayLike, what: str) -> bytes:
        Dv = np.ascontiguousarray(D, dtype=np.float64)
        if Dv.size != self.ndv:
            raise InputError(STATUS["CGRID_ERR_INVALID_ARG"],
                             f"CGRID_ERR_INVALID_ARG: {what} has {Dv.size} values, expected {self.ndv}")
        return _npy(Dv.reshape(-1))

    # ---- deformation ------------------------------------------------------
    def deform(self, D: ArrayLike, *, check_bounds: bool = True, copy: bool = True) -> Dict[str, np.ndarray]:
        """Make D the service's design (PUT /v1/design: a new revision,
        checked against the bounds and `checks:`) and return {name: points
        (npts, dim)} of every geometry and point set at that revision.
        The arrays are the client's own (copy is accepted for Case's
        signature); the service always checks, so check_bounds=False is
        refused."""
        if not check_bounds:
            raise InputError(STATUS["CGRID_ERR_INVALID_ARG"],
                             "CGRID_ERR_INVALID_ARG: the service always checks bounds and checks:")
        body = self._D(D, "design vector")
        design, rev = self._call("PUT", "/v1/design", body, ctype=NPY)
        rev = int(design.get("revision", rev)) if isinstance(design, dict) else rev
        self.last_revision = rev
        return {name: self.points(name, rev) for name in self.geometries}

    def points(self, name: str, revision: Optional[int] = None) -> np.ndarray:
        """The points (npts, dim) of geometry or point set `name` at
        `revision` (None: the service's current one)."""
        q = "" if revision is None else f"?revision={int(revision)}"
        x, _ = self._call("GET", self._path(name) + "/points" + q, npy=True)
        return x

    def deformed(self, name: str) -> np.ndarray:
        """Points of `name` at this client's last deform (Case.deformed)."""
        if self.last_revision is None:
            raise Error(STATUS["CGRID_ERR_STATE"], "CGRID_ERR_STATE: nothing deformed yet (call deform first)")
        return self.points(name, self.last_revision)

    def jvp(self, name: str, v: ArrayLike, *, out: Optional[np.ndarray] = None) -> np.ndarray:
        """J v for geometry `name`: (npts, dim)."""
        dx, _ = self._call("POST", self._path(name) + "/jvp", self._D(v, "vector"), ctype=NPY, npy=True)
        return _into(out, dx, name)

    def vjp(self, seeds: Mapping[str, ArrayLike], *, out: Optional[np.ndarray] = None) -> np.ndarray:
        """Sum over the geometries given of J^T u, seeds {name: u (npts,
        dim)}: (ndv,). One request per seed; with several the sum is done
        here, so it can differ from Case's in the last bits."""
        total = None
        for name, u in seeds.items():
            g, _ = self._call("POST", self._path(name) + "/vjp", _npy(np.asarray(u, dtype=np.float64)),
                              ctype=NPY, npy=True)
            total = g if total is None else total + g
        if total is None:
            total = np.zeros(self.ndv)
        return _into(out, total, "vjp")

    def jacobian(self, name: str, *, out: Optional[np.ndarray] = None) -> np.ndarray:
        """Dense dx/dD of `name`, (npts*dim, ndv), row p*dim + c."""
        J, _ = self._call("GET", self._path(name) + "/jacobian", npy=True)
        return _into(out, J, name)

    def add_pointset(self, name: str, points: ArrayLike, grids: Optional[Sequence[str]] = None) -> None:
        """Register points (npts, 2|3) as point set `name` (POST
        /v1/pointsets): from then on they deform with the model. grids:
        the control grids that may move them (None: every grid that holds
        one of the points, as Case.add_pointset)."""
        q = {"name": name}
        if grids is not None:
            q["grids"] = ",".join(grids)
        self._call("POST", "/v1/pointsets?" + urllib.parse.urlencode(q), _npy(np.asarray(points, dtype=np.float64)),
                   ctype=NPY)
        self.info()

    def close(self) -> None:
        """Nothing to free (each request is its own connection); for Case's
        interface."""

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"cgrid.Client({self.url!r}; {self.ndv} design variables)"
