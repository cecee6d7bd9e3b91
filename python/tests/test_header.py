"""The cffi declarations (ABI mode, no compiler) against the bundled
include/cgrid.h: every function prototype and struct body declared in
cgrid._lib.CDEF must appear in the header, whitespace aside."""

import re

import cgrid
from cgrid import _lib


def squash(s):
    return re.sub(r"\s+", "", s)


def header_text():
    text = (_lib.PACKAGE_DIR / "include" / "cgrid.h").read_text()
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    for name, value in re.findall(r"#define\s+(CGRID_\w+)\s+(\d+)\s*$", text, flags=re.M):
        text = re.sub(rf"\b{name}\b", value, text)
    return squash(text)


def test_declarations_match_the_header():
    header = header_text()
    checked = 0
    for stmt in _lib.CDEF.split(";"):
        s = squash(stmt)
        if not s or s.startswith("typedefint") or re.match(r"typedefstruct\w+\*", s):
            continue
        if s.startswith("typedefstruct{"):  # test_struct_layouts_match_the_header
            continue
        assert s + ";" in header, f"not in cgrid.h: {stmt.strip()}"
        checked += 1
    assert checked >= 30, checked


def test_struct_layouts_match_the_header():
    header = header_text()
    cdef = squash(_lib.CDEF)
    structs = re.findall(r"typedefstruct\{(.*?)\}(\w+);", cdef)
    assert {n for _, n in structs} == {"cgrid_geometry_info", "cgrid_fit_opts", "cgrid_fit_info",
                                       "cgrid_mesh_quality_info"}
    for body, name in structs:
        m = re.search(r"typedefstruct\{([^{}]*?)\}" + name + ";", header)
        assert m, name
        assert m.group(1) == body, name
