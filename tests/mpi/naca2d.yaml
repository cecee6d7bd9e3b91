# 2-D: a generated NACA 0012 in one control grid, design faces below and
# above, the trailing-edge points held (fixed points from every rank).
solver: {mg_precision: double}
geometries:
  - name: airfoil
    naca: "0012"
    points: 201
control_grids:
  - name: box
    dims: [21, 11]
    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}
    faces:
      jmin: {type: design, even: 8, direction: [0, 1]}
      jmax: {type: design, even: 8, direction: [0, 1]}
fixed_points:
  - {geometry: airfoil, box: {lo: [0.97, -1], hi: [1.1, 1]}}
