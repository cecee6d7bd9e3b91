# The paper's Fig. 4 set-up: NACA 0012 in a 201x81 control grid with 32 + 32
# vertical design variables; the lower surface is fitted to a target and the
# upper surface is held only by being in the cost function. `cgrid demo fig4`
# runs it and writes the target; by hand, from this folder:
#   cgrid demo fig4 -o demo-out
#   cgrid fit fig4.yaml --target airfoil=demo-out/fig4_target.dat -o fit-out
# The paper's repeat with grid half-heights 0.1 .. 0.5: change box.lo/hi.
geometries:
  - {name: airfoil, naca: "0012", points: 201}
solver: {rtol: 1.0e-11}
control_grids:
  - name: box
    dims: [201, 81]
    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}
    faces:
      imin: fixed
      imax: fixed
      jmin: {type: design, even: 32, direction: [0, 1]}
      jmax: {type: design, even: 32, direction: [0, 1]}
