# The paper's Figs. 15/16 set-up: a NACA 0012 wing (span 3, 11 sections) and a
# rib-and-spar structure as its own geometry, in a 21x11x11 control grid with a
# 6x6x2 design grid, the root fixed, face smoothing on the tip plane. wing.dv
# cambers the tip's upper and lower lines alike; the camber falls linearly to
# the root and the structure stays inside the skin (`cgrid demo wing`):
#   cgrid deform wing.yaml --dv wing.dv -o out
geometries:
  - {name: skin, file: wing_skin.pts, dim: 3}
  - {name: structure, file: wing_structure.pts, dim: 3}
solver: {rtol: 1.0e-12}
control_grids:
  - name: wing_box
    dims: [21, 11, 11]
    box: {lo: [-0.25, -0.3, 0], hi: [1.25, 0.3, 3]}
    stations:
      i: [0, 0.2, 0.4, 0.6, 0.8, 1]
      j: [0, 0.2, 0.4, 0.6, 0.8, 1]
      k: [0, 1]
    faces:
      kmin: fixed
      jmin: {type: design, direction: [0, 1, 0]}
      jmax: {type: design, direction: [0, 1, 0]}
      kmax: {type: design, direction: [0, 1, 0], smoothing: true}
