# The paper's Fig. 3 set-up as a case file: a generated NACA 0012 in a
# 21x11 control grid, vertical design variables on the lower and upper faces.
geometries:
  - name: airfoil
    naca: "0012"
    points: 201
control_grids:
  - name: box
    dims: [21, 11]
    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}
    faces:
      imin: fixed
      imax: fixed
      jmin: {type: design, even: 8, direction: [0, 1]}
      jmax: {type: design, even: 8, direction: [0, 1]}
