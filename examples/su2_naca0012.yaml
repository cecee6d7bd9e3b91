# Deform SU2's NACA 0012 Euler mesh, the airfoil and the volume mesh around
# it, through one control grid. Every mesh point inside the grid moves with
# the smooth perturbation (move: all), so the elements keep their shape.
# The grid's outer faces are fixed: the perturbation fades to zero at its
# edge and meets the points outside, which stay put, without a jump; so
# `cgrid check` warns, as it should, that the 1829 far-field points of the
# 5233 lie outside every grid and do not move. The
# design variables are interior control nodes (DESIGN.md, interior design
# variables) one row above (upper.0..5) and one row below (lower.0..5) the
# chord line, at x = 0.15, 0.30, ..., 0.90, moving along y.
geometries:
  - name: mesh
    file: ../data/mesh_NACA0012_inv.su2
    move: all
control_grids:
  - name: box
    dims: [16, 11]                               # nodes 0.15 apart in x, 0.09 in y
    box: {lo: [-0.6, -0.45], hi: [1.65, 0.45]}   # faces not listed are fixed
    interior:
      - {name: upper.0, nodes: [[5, 6]], direction: [0, 1]}
      - {name: upper.1, nodes: [[6, 6]], direction: [0, 1]}
      - {name: upper.2, nodes: [[7, 6]], direction: [0, 1]}
      - {name: upper.3, nodes: [[8, 6]], direction: [0, 1]}
      - {name: upper.4, nodes: [[9, 6]], direction: [0, 1]}
      - {name: upper.5, nodes: [[10, 6]], direction: [0, 1]}
      - {name: lower.0, nodes: [[5, 4]], direction: [0, 1]}
      - {name: lower.1, nodes: [[6, 4]], direction: [0, 1]}
      - {name: lower.2, nodes: [[7, 4]], direction: [0, 1]}
      - {name: lower.3, nodes: [[8, 4]], direction: [0, 1]}
      - {name: lower.4, nodes: [[9, 4]], direction: [0, 1]}
      - {name: lower.5, nodes: [[10, 4]], direction: [0, 1]}
