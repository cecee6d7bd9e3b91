#!/usr/bin/env python3
"""Split a 2-D SU2 mesh into N files by blocks of consecutive points, as
`partition: {files: ...}` reads them: part r holds points
[n*r//N, n*(r+1)//N) in order, the elements and marker elements whose points
all lie in it (renumbered), and the markers that keep an element.

usage: split_su2.py MESH.su2 N OUT_PATTERN   (OUT_PATTERN with one %d)"""
import sys


def read(path):
    lines = [l.split('%')[0].strip() for l in open(path)]
    lines = [l for l in lines if l]
    i, elems, pts, markers, dim = 0, [], [], [], 2
    while i < len(lines):
        key, _, val = lines[i].partition('=')
        key, val = key.strip(), val.strip()
        if key == 'NDIME':
            dim = int(val)
        elif key == 'NELEM':
            n = int(val.split()[0])
            elems = [list(map(int, l.split())) for l in lines[i + 1:i + 1 + n]]
            i += n
        elif key == 'NPOIN':
            n = int(val.split()[0])
            pts = [l.split()[:dim] for l in lines[i + 1:i + 1 + n]]
            i += n
        elif key == 'MARKER_TAG':
            tag = val
            n = int(lines[i + 1].partition('=')[2])
            markers.append((tag, [list(map(int, l.split())) for l in lines[i + 2:i + 2 + n]]))
            i += n + 1
        i += 1
    return dim, elems, pts, markers


NODES = {3: 2, 5: 3, 9: 4, 10: 4, 12: 8, 13: 6, 14: 5}  # VTK type -> nodes


def main():
    path, nparts, pattern = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    dim, elems, pts, markers = read(path)
    n = len(pts)
    for r in range(nparts):
        lo, hi = n * r // nparts, n * (r + 1) // nparts

        def keep(e):
            nodes = e[1:1 + NODES[e[0]]]
            if all(lo <= q < hi for q in nodes):
                return [e[0]] + [q - lo for q in nodes]
            return None

        el = [k for k in map(keep, elems) if k]
        mk = [(t, [k for k in map(keep, es) if k]) for t, es in markers]
        mk = [(t, es) for t, es in mk if es]
        with open(pattern % r, 'w') as f:
            f.write('NDIME= %d\nNELEM= %d\n' % (dim, len(el)))
            for k, e in enumerate(el):
                f.write('\t'.join(map(str, e + [k])) + '\n')
            f.write('NPOIN= %d\n' % (hi - lo))
            for k in range(lo, hi):
                f.write('\t'.join(pts[k] + [str(k - lo)]) + '\n')
            f.write('NMARK= %d\n' % len(mk))
            for t, es in mk:
                f.write('MARKER_TAG= %s\nMARKER_ELEMS= %d\n' % (t, len(es)))
                for e in es:
                    f.write('\t'.join(map(str, e)) + '\n')


if __name__ == '__main__':
    main()
