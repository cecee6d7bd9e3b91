"""cgrid: control-grid geometry parameterization (Anderson, Karman,
Burdyshaw, AIAA J. 47(6), 2009) from Python.

Bindings of the C library libcgrid (bundled in this package) through cffi;
the numerics are all in the library. Start with cgrid.Case:

    import cgrid
    c = cgrid.Case("examples/naca0012.yaml")
    x = c.deform([0.01] * c.ndv)["airfoil"]   # (201, 2) float64

Failures raise cgrid.Error, bad input its subclass cgrid.InputError, with
the library's message. cgrid.Client has the same verbs against the
service `cgrid serve` (HTTP). cgrid.openmdao has an OpenMDAO component.
"""

from ._case import Case, FitResult, Quality
from ._lib import STATUS, Error, InputError, ffi, lib
from ._client import Client

__version__ = ffi.string(lib.cgrid_version()).decode()


def library_path() -> str:
    """Path of the libcgrid shared library in use."""
    from ._lib import _library_path

    return _library_path()


def cli_path() -> str:
    """Path of the `cgrid` command built with the bundled library."""
    from ._lib import PACKAGE_DIR

    return str(PACKAGE_DIR / "bin" / "cgrid")


__all__ = ["Case", "Client", "Error", "InputError", "FitResult", "Quality", "STATUS", "library_path", "cli_path"]

for _cls in (Case, Client, FitResult, Quality):
    _cls.__module__ = "cgrid"
