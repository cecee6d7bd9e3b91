# The paper's Fig. 17 set-up: a manifold's lower and upper walls and the blocks
# between its channels, 7 + 7 vertical design variables on the walls, each
# driving the front and rear design point alike (the rear face's variables
# copied onto the front), face smoothing on the front and rear faces: the
# walls stay planar across the depth (`cgrid demo manifold`):
#   cgrid deform manifold.yaml --dv manifold.dv -o out
geometries:
  - {name: manifold, file: manifold.pts, dim: 3}
solver: {rtol: 1.0e-12}
control_grids:
  - name: box
    dims: [41, 13, 5]
    box: {lo: [0, -0.1, 0], hi: [4, 1.1, 0.5]}
    stations:
      i: [0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1]
      j: [0, 1]
      k: [0, 1]
    faces:
      jmin: {type: design, direction: [0, 1, 0]}
      jmax: {type: design, direction: [0, 1, 0]}
      kmin: {type: design, direction: [0, 1, 0], smoothing: true}
      kmax: {type: design, direction: [0, 1, 0], smoothing: true}
design_variables:
  - {name: lower.1, link: [box.jmin.1.0, box.jmin.1.1]}
  - {name: lower.2, link: [box.jmin.2.0, box.jmin.2.1]}
  - {name: lower.3, link: [box.jmin.3.0, box.jmin.3.1]}
  - {name: lower.4, link: [box.jmin.4.0, box.jmin.4.1]}
  - {name: lower.5, link: [box.jmin.5.0, box.jmin.5.1]}
  - {name: lower.6, link: [box.jmin.6.0, box.jmin.6.1]}
  - {name: lower.7, link: [box.jmin.7.0, box.jmin.7.1]}
  - {name: upper.1, link: [box.jmax.1.0, box.jmax.1.1]}
  - {name: upper.2, link: [box.jmax.2.0, box.jmax.2.1]}
  - {name: upper.3, link: [box.jmax.3.0, box.jmax.3.1]}
  - {name: upper.4, link: [box.jmax.4.0, box.jmax.4.1]}
  - {name: upper.5, link: [box.jmax.5.0, box.jmax.5.1]}
  - {name: upper.6, link: [box.jmax.6.0, box.jmax.6.1]}
  - {name: upper.7, link: [box.jmax.7.0, box.jmax.7.1]}
