# 3-D, two control grids: the sphere's points (data/meshpoints_sphere_orig.npy)
# split between a left and a right box that share the plane x = -20.
solver: {mg_precision: double}
geometries:
  - name: sphere
    file: ../../data/meshpoints_sphere_orig.npy
control_grids:
  - name: left
    dims: [9, 7, 7]
    box: {lo: [-62, -51, -41], hi: [-20, 30, 41]}
    faces:
      jmin: {type: design, even: 3, direction: [0, 1, 0]}
      kmax: {type: design, even: 3, direction: [0, 0, 1]}
  - name: right
    dims: [9, 7, 7]
    box: {lo: [-20, -51, -41], hi: [19, 30, 41]}
    faces:
      jmax: {type: design, even: 3, direction: [0, 1, 0]}
      imax: {type: design, even: 2}
