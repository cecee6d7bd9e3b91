# The control-grid half of `cgrid demo ffd-vs-cgrid`: demo naca0012's grid
# and design four times larger (ffd-vs-cgrid.dv). The demo fits a 4x4x2 FFD
# lattice with as many variables to the shape this makes and rates both on
# a background mesh; `cgrid deform ffd-vs-cgrid.yaml --dv ffd-vs-cgrid.dv -o out`
# makes the control grid's shape.
geometries:
  - {name: airfoil, naca: "0012", points: 201}
control_grids:
  - name: box
    dims: [21, 11]
    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}
    faces:
      imin: fixed
      imax: fixed
      jmin: {type: design, even: 8, direction: [0, 1]}
      jmax: {type: design, even: 8, direction: [0, 1]}
